/* The serial framing from the command line, for firmware/tests/test_framing.py
 * (which holds it to the rules of docs/protocol.md written out in Python):
 *   frame_tool encode HEX   the datagram's frame, in hex, or "invalid"
 *   frame_tool decode       the bytes off a line, in hex on stdin: a line per frame
 *                           ("frame HEX") or malformed one ("malformed"),
 *                           then "counts FRAMES TRUNCATED OVERSIZE DISCARDED" */
#include <stdio.h>
#include <string.h>

#include "cpdip_fw/framing.h"

static int nibble(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

/* hex into out (cap bytes): the byte count, or -1 */
static long parse(const char* hex, unsigned char* out, size_t cap) {
  const size_t len = strlen(hex);
  size_t i;
  if (len % 2u != 0u || len / 2u > cap) return -1;
  for (i = 0; i < len / 2u; ++i) {
    const int hi = nibble(hex[2u * i]), lo = nibble(hex[2u * i + 1u]);
    if (hi < 0 || lo < 0) return -1;
    out[i] = (unsigned char)(hi * 16 + lo);
  }
  return (long)(len / 2u);
}

static void print_hex(const unsigned char* b, size_t n) {
  size_t i;
  for (i = 0; i < n; ++i) printf("%02x", b[i]);
}

static unsigned char bytes[1u << 20];

/* hex on stdin, whitespace skipped, into bytes: the count, or -1 */
static long read_stdin(void) {
  long n = 0;
  int c, hi = -1;
  while ((c = getchar()) != EOF) {
    int v;
    if (c == ' ' || c == '\n' || c == '\r' || c == '\t') continue;
    v = nibble((char)c);
    if (v < 0) return -1;
    if (hi < 0) {
      hi = v;
    } else {
      if ((size_t)n >= sizeof bytes) return -1;
      bytes[n++] = (unsigned char)(hi * 16 + v);
      hi = -1;
    }
  }
  return hi < 0 ? n : -1;
}

int main(int argc, char** argv) {
  long n;
  const int encode = argc == 3 && strcmp(argv[1], "encode") == 0;
  const int decode = argc == 2 && strcmp(argv[1], "decode") == 0;
  if (!encode && !decode) {
    fprintf(stderr, "usage: frame_tool encode HEX | frame_tool decode < HEX\n");
    return 2;
  }
  n = encode ? parse(argv[2], bytes, sizeof bytes) : read_stdin();
  if (n < 0) {
    fprintf(stderr, "frame_tool: not hex bytes (at most %u)\n", (unsigned)sizeof bytes);
    return 2;
  }
  if (encode) {
    unsigned char frame[CPDIP_FW_FRAME_MAX];
    const long m = cpdip_fw_frame_encode(bytes, (size_t)n, frame, sizeof frame);
    if (m < 0) {
      printf("invalid\n");
    } else {
      print_hex(frame, (size_t)m);
      printf("\n");
    }
  } else {
    cpdip_fw_deframer d;
    long i;
    cpdip_fw_deframer_reset(&d);
    for (i = 0; i < n; ++i) {
      size_t got = 0;
      const int r = cpdip_fw_deframer_push(&d, bytes[i], &got);
      if (r == 1) {
        printf("frame ");
        print_hex(d.buf, got);
        printf("\n");
      } else if (r < 0) {
        printf("malformed\n");
      }
    }
    printf("counts %lu %lu %lu %lu\n", (unsigned long)d.frames, (unsigned long)d.truncated,
           (unsigned long)d.oversize, (unsigned long)d.discarded);
  }
  return 0;
}
