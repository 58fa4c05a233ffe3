/* The network plant protocol's codec (protocol.h). */
#include "cpdip_fw/protocol.h"

#include "bytes.h"

/* the reflected polynomial 0xEDB88320's remainders of each byte (Sarwate's
 * table: one lookup a byte; 1 KB of flash on a board) */
static const uint32_t crc_table[256] = {
    0x00000000u, 0x77073096u, 0xEE0E612Cu, 0x990951BAu, 0x076DC419u, 0x706AF48Fu, 0xE963A535u,
    0x9E6495A3u, 0x0EDB8832u, 0x79DCB8A4u, 0xE0D5E91Eu, 0x97D2D988u, 0x09B64C2Bu, 0x7EB17CBDu,
    0xE7B82D07u, 0x90BF1D91u, 0x1DB71064u, 0x6AB020F2u, 0xF3B97148u, 0x84BE41DEu, 0x1ADAD47Du,
    0x6DDDE4EBu, 0xF4D4B551u, 0x83D385C7u, 0x136C9856u, 0x646BA8C0u, 0xFD62F97Au, 0x8A65C9ECu,
    0x14015C4Fu, 0x63066CD9u, 0xFA0F3D63u, 0x8D080DF5u, 0x3B6E20C8u, 0x4C69105Eu, 0xD56041E4u,
    0xA2677172u, 0x3C03E4D1u, 0x4B04D447u, 0xD20D85FDu, 0xA50AB56Bu, 0x35B5A8FAu, 0x42B2986Cu,
    0xDBBBC9D6u, 0xACBCF940u, 0x32D86CE3u, 0x45DF5C75u, 0xDCD60DCFu, 0xABD13D59u, 0x26D930ACu,
    0x51DE003Au, 0xC8D75180u, 0xBFD06116u, 0x21B4F4B5u, 0x56B3C423u, 0xCFBA9599u, 0xB8BDA50Fu,
    0x2802B89Eu, 0x5F058808u, 0xC60CD9B2u, 0xB10BE924u, 0x2F6F7C87u, 0x58684C11u, 0xC1611DABu,
    0xB6662D3Du, 0x76DC4190u, 0x01DB7106u, 0x98D220BCu, 0xEFD5102Au, 0x71B18589u, 0x06B6B51Fu,
    0x9FBFE4A5u, 0xE8B8D433u, 0x7807C9A2u, 0x0F00F934u, 0x9609A88Eu, 0xE10E9818u, 0x7F6A0DBBu,
    0x086D3D2Du, 0x91646C97u, 0xE6635C01u, 0x6B6B51F4u, 0x1C6C6162u, 0x856530D8u, 0xF262004Eu,
    0x6C0695EDu, 0x1B01A57Bu, 0x8208F4C1u, 0xF50FC457u, 0x65B0D9C6u, 0x12B7E950u, 0x8BBEB8EAu,
    0xFCB9887Cu, 0x62DD1DDFu, 0x15DA2D49u, 0x8CD37CF3u, 0xFBD44C65u, 0x4DB26158u, 0x3AB551CEu,
    0xA3BC0074u, 0xD4BB30E2u, 0x4ADFA541u, 0x3DD895D7u, 0xA4D1C46Du, 0xD3D6F4FBu, 0x4369E96Au,
    0x346ED9FCu, 0xAD678846u, 0xDA60B8D0u, 0x44042D73u, 0x33031DE5u, 0xAA0A4C5Fu, 0xDD0D7CC9u,
    0x5005713Cu, 0x270241AAu, 0xBE0B1010u, 0xC90C2086u, 0x5768B525u, 0x206F85B3u, 0xB966D409u,
    0xCE61E49Fu, 0x5EDEF90Eu, 0x29D9C998u, 0xB0D09822u, 0xC7D7A8B4u, 0x59B33D17u, 0x2EB40D81u,
    0xB7BD5C3Bu, 0xC0BA6CADu, 0xEDB88320u, 0x9ABFB3B6u, 0x03B6E20Cu, 0x74B1D29Au, 0xEAD54739u,
    0x9DD277AFu, 0x04DB2615u, 0x73DC1683u, 0xE3630B12u, 0x94643B84u, 0x0D6D6A3Eu, 0x7A6A5AA8u,
    0xE40ECF0Bu, 0x9309FF9Du, 0x0A00AE27u, 0x7D079EB1u, 0xF00F9344u, 0x8708A3D2u, 0x1E01F268u,
    0x6906C2FEu, 0xF762575Du, 0x806567CBu, 0x196C3671u, 0x6E6B06E7u, 0xFED41B76u, 0x89D32BE0u,
    0x10DA7A5Au, 0x67DD4ACCu, 0xF9B9DF6Fu, 0x8EBEEFF9u, 0x17B7BE43u, 0x60B08ED5u, 0xD6D6A3E8u,
    0xA1D1937Eu, 0x38D8C2C4u, 0x4FDFF252u, 0xD1BB67F1u, 0xA6BC5767u, 0x3FB506DDu, 0x48B2364Bu,
    0xD80D2BDAu, 0xAF0A1B4Cu, 0x36034AF6u, 0x41047A60u, 0xDF60EFC3u, 0xA867DF55u, 0x316E8EEFu,
    0x4669BE79u, 0xCB61B38Cu, 0xBC66831Au, 0x256FD2A0u, 0x5268E236u, 0xCC0C7795u, 0xBB0B4703u,
    0x220216B9u, 0x5505262Fu, 0xC5BA3BBEu, 0xB2BD0B28u, 0x2BB45A92u, 0x5CB36A04u, 0xC2D7FFA7u,
    0xB5D0CF31u, 0x2CD99E8Bu, 0x5BDEAE1Du, 0x9B64C2B0u, 0xEC63F226u, 0x756AA39Cu, 0x026D930Au,
    0x9C0906A9u, 0xEB0E363Fu, 0x72076785u, 0x05005713u, 0x95BF4A82u, 0xE2B87A14u, 0x7BB12BAEu,
    0x0CB61B38u, 0x92D28E9Bu, 0xE5D5BE0Du, 0x7CDCEFB7u, 0x0BDBDF21u, 0x86D3D2D4u, 0xF1D4E242u,
    0x68DDB3F8u, 0x1FDA836Eu, 0x81BE16CDu, 0xF6B9265Bu, 0x6FB077E1u, 0x18B74777u, 0x88085AE6u,
    0xFF0F6A70u, 0x66063BCAu, 0x11010B5Cu, 0x8F659EFFu, 0xF862AE69u, 0x616BFFD3u, 0x166CCF45u,
    0xA00AE278u, 0xD70DD2EEu, 0x4E048354u, 0x3903B3C2u, 0xA7672661u, 0xD06016F7u, 0x4969474Du,
    0x3E6E77DBu, 0xAED16A4Au, 0xD9D65ADCu, 0x40DF0B66u, 0x37D83BF0u, 0xA9BCAE53u, 0xDEBB9EC5u,
    0x47B2CF7Fu, 0x30B5FFE9u, 0xBDBDF21Cu, 0xCABAC28Au, 0x53B39330u, 0x24B4A3A6u, 0xBAD03605u,
    0xCDD70693u, 0x54DE5729u, 0x23D967BFu, 0xB3667A2Eu, 0xC4614AB8u, 0x5D681B02u, 0x2A6F2B94u,
    0xB40BBE37u, 0xC30C8EA1u, 0x5A05DF1Bu, 0x2D02EF8Du};

uint32_t cpdip_fw_crc32(const uint8_t* bytes, size_t n) {
  uint32_t crc = 0xFFFFFFFFu;
  size_t i;
  for (i = 0; i < n; ++i) crc = (crc >> 8) ^ crc_table[(crc ^ bytes[i]) & 0xFFu];
  return crc ^ 0xFFFFFFFFu;
}

static void header(uint8_t* p, uint8_t type, uint16_t size, uint32_t seq) {
  put32(p + CPDIP_FW_AT_MAGIC, CPDIP_FW_MAGIC);
  p[CPDIP_FW_AT_VERSION] = (uint8_t)CPDIP_FW_VERSION;
  p[CPDIP_FW_AT_TYPE] = type;
  put16(p + CPDIP_FW_AT_SIZE, size);
  put32(p + CPDIP_FW_AT_SEQUENCE, seq);
}

/* the CRC is each type's last field, of the bytes before it */
static int check_header(const uint8_t* p, size_t n, uint8_t type, size_t size) {
  if (n != size) return CPDIP_FW_E_SIZE;
  if (get32(p + CPDIP_FW_AT_MAGIC) != CPDIP_FW_MAGIC) return CPDIP_FW_E_MAGIC;
  if (p[CPDIP_FW_AT_VERSION] != CPDIP_FW_VERSION) return CPDIP_FW_E_VERSION;
  if (p[CPDIP_FW_AT_TYPE] != type) return CPDIP_FW_E_TYPE;
  if (get16(p + CPDIP_FW_AT_SIZE) != size) return CPDIP_FW_E_SIZE;
  if (get32(p + size - 4) != cpdip_fw_crc32(p, size - 4)) return CPDIP_FW_E_CRC;
  return CPDIP_FW_OK;
}

void cpdip_fw_encode_measurement(const cpdip_fw_measurement* m,
                                 uint8_t out[CPDIP_FW_MEASUREMENT_SIZE]) {
  int i;
  header(out, (uint8_t)CPDIP_FW_TYPE_MEASUREMENT, (uint16_t)CPDIP_FW_MEASUREMENT_SIZE, m->sequence);
  put32(out + CPDIP_FW_MEASUREMENT_AT_STATUS, m->status);
  put64(out + CPDIP_FW_MEASUREMENT_AT_TIME, m->plant_time_ns);
  for (i = 0; i < 3; ++i) {
    put32(out + CPDIP_FW_MEASUREMENT_AT_COUNTS + 4 * i, (uint32_t)m->counts[i]);
  }
  put32(out + CPDIP_FW_MEASUREMENT_AT_COMMAND_SEQUENCE, m->command_sequence);
  put32(out + CPDIP_FW_MEASUREMENT_AT_APPLIED, float_bits(m->applied_v));
  put32(out + CPDIP_FW_MEASUREMENT_AT_CRC, cpdip_fw_crc32(out, CPDIP_FW_MEASUREMENT_AT_CRC));
}

void cpdip_fw_encode_command(const cpdip_fw_command* c, uint8_t out[CPDIP_FW_COMMAND_SIZE]) {
  header(out, (uint8_t)CPDIP_FW_TYPE_COMMAND, (uint16_t)CPDIP_FW_COMMAND_SIZE, c->sequence);
  put32(out + CPDIP_FW_COMMAND_AT_FLAGS, c->flags);
  put64(out + CPDIP_FW_COMMAND_AT_TIME, c->runner_time_ns);
  put32(out + CPDIP_FW_COMMAND_AT_VOLTS, float_bits(c->command_v));
  put32(out + CPDIP_FW_COMMAND_AT_CRC, cpdip_fw_crc32(out, CPDIP_FW_COMMAND_AT_CRC));
}

int cpdip_fw_decode_measurement(const uint8_t* p, size_t n, cpdip_fw_measurement* out) {
  int i;
  const int e = check_header(p, n, (uint8_t)CPDIP_FW_TYPE_MEASUREMENT, CPDIP_FW_MEASUREMENT_SIZE);
  if (e != CPDIP_FW_OK) return e;
  out->sequence = get32(p + CPDIP_FW_AT_SEQUENCE);
  out->status = get32(p + CPDIP_FW_MEASUREMENT_AT_STATUS);
  out->plant_time_ns = get64(p + CPDIP_FW_MEASUREMENT_AT_TIME);
  /* two's complement on the wire; the conversion of a value above INT32_MAX
   * is implementation-defined in C99, so it is done by arithmetic */
  for (i = 0; i < 3; ++i) {
    const uint32_t u = get32(p + CPDIP_FW_MEASUREMENT_AT_COUNTS + 4 * i);
    out->counts[i] = u <= 0x7FFFFFFFu ? (int32_t)u : -(int32_t)(~u) - 1;
  }
  out->command_sequence = get32(p + CPDIP_FW_MEASUREMENT_AT_COMMAND_SEQUENCE);
  out->applied_v = bits_float(get32(p + CPDIP_FW_MEASUREMENT_AT_APPLIED));
  return CPDIP_FW_OK;
}

int cpdip_fw_decode_command(const uint8_t* p, size_t n, cpdip_fw_command* out) {
  const int e = check_header(p, n, (uint8_t)CPDIP_FW_TYPE_COMMAND, CPDIP_FW_COMMAND_SIZE);
  if (e != CPDIP_FW_OK) return e;
  out->sequence = get32(p + CPDIP_FW_AT_SEQUENCE);
  out->flags = get32(p + CPDIP_FW_COMMAND_AT_FLAGS);
  out->runner_time_ns = get64(p + CPDIP_FW_COMMAND_AT_TIME);
  out->command_v = bits_float(get32(p + CPDIP_FW_COMMAND_AT_VOLTS));
  return CPDIP_FW_OK;
}

void cpdip_fw_window_reset(cpdip_fw_window* w) {
  w->any = 0;
  w->first = w->newest = 0;
  w->seen = 0;
}

int cpdip_fw_window_accept(cpdip_fw_window* w, uint32_t seq) {
  uint32_t ahead, behind;
  uint64_t bit;
  if (!w->any) {
    w->any = 1;
    w->first = w->newest = seq;
    w->seen = 1;
    return CPDIP_FW_SEQ_NEWEST;
  }
  /* serial-number arithmetic: seq is ahead when seq - newest, mod 2^32, is in (0, 2^31) */
  ahead = seq - w->newest;
  if (ahead != 0u && ahead < 0x80000000u) {
    w->seen = ahead >= 64u ? 0u : w->seen << ahead;
    w->seen |= 1u;
    w->newest = seq;
    return CPDIP_FW_SEQ_NEWEST;
  }
  behind = w->newest - seq; /* 0 (the newest itself) or 2^31 and more behind */
  if (behind >= 64u) return CPDIP_FW_SEQ_TOO_OLD;
  bit = (uint64_t)1u << behind;
  if (w->seen & bit) return CPDIP_FW_SEQ_DUPLICATE;
  w->seen |= bit;
  return CPDIP_FW_SEQ_LATE;
}
