/* The firmware tests' one check (check.h). */
#include "check.h"

#include <stdio.h>

static int failures;
static void (*out)(const char*);

void cpdip_fw_check_begin(void (*say)(const char* line)) {
  failures = 0;
  out = say;
}

int cpdip_fw_check_failures(void) { return failures; }

void cpdip_fw_check_at(int ok, const char* what, const char* file, int line) {
  char text[256];
  if (ok) return;
  ++failures;
  if (out == NULL) return;
  (void)snprintf(text, sizeof text, "%s:%d: %s", file, line, what); /* (cut at 255: a line) */
  out(text);
}
