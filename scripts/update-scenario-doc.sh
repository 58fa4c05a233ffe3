#!/usr/bin/env bash
# Rewrites the every-key block of docs/scenario-files.md from `cpdip scenario`
# (the test ScenarioFile.TheDocumentationShowsThePrintedScenario checks they agree).
set -euo pipefail
cd "$(dirname "$0")/.."
cli=${1:-build/apps/cpdip/cpdip}
doc=docs/scenario-files.md
head=$(sed -n '1,/^```toml$/p' "$doc")
tail=$(sed -n '/^<!-- end of the printed scenario -->$/,$p' "$doc")
{ printf '%s\n' "$head"; "$cli" scenario; echo '```'; printf '%s\n' "$tail"; } > "$doc.new"
mv "$doc.new" "$doc"
