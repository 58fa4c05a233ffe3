#!/usr/bin/env bash
# Rewrites the built-in rig block of docs/rig-files.md from `cpdip params`
# (the test RigFile.DocumentationShowsTheBuiltInRigAsPrinted checks they agree).
set -euo pipefail
cd "$(dirname "$0")/.."
cli=${1:-build/apps/cpdip/cpdip}
doc=docs/rig-files.md
head=$(sed -n '1,/^```toml$/p' "$doc")
{ printf '%s\n' "$head"; "$cli" params; echo '```'; } > "$doc.new"
mv "$doc.new" "$doc"
