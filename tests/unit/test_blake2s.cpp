// The firmware's BLAKE2s (firmware/src/blake2s.c) against what is outside
// it: RFC 7693's own test vectors (Appendix B's "abc", Appendix E's
// self-test over 48 keyed and unkeyed digests), and OpenSSL's keyed BLAKE2s
// (EVP_MAC "BLAKE2SMAC") on seeded random keys, messages and lengths.
#include <gtest/gtest.h>
#include <openssl/core_names.h>
#include <openssl/evp.h>
#include <openssl/params.h>

#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "cpdip_fw/blake2s.h"
#include "cpdip_fw/error.h"

namespace {

std::string Hex(const std::uint8_t* p, std::size_t n) {
  static const char* digits = "0123456789abcdef";
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    s += digits[p[i] >> 4];
    s += digits[p[i] & 15];
  }
  return s;
}

// RFC 7693 Appendix B: BLAKE2s-256("abc")
TEST(Blake2s, TheRfcsAbcExample) {
  std::array<std::uint8_t, 32> md{};
  const std::uint8_t abc[] = {'a', 'b', 'c'};
  ASSERT_EQ(cpdip_fw_blake2s(md.data(), 32, nullptr, 0, abc, 3), CPDIP_FW_OK);
  EXPECT_EQ(Hex(md.data(), 32), "508c5e8c327c14e2e1a72ba34eeb452f37458b209ed63a294d999b4c86675982");
}

// RFC 7693 Appendix E: the self-test's sequences, and its grand hash of the
// 48 digests (lengths 16, 20, 28, 32; messages of 0, 3, 64, 65, 255, 1024
// bytes; each unkeyed and keyed)
void SelftestSeq(std::uint8_t* out, std::size_t len, std::uint32_t seed) {
  std::uint32_t a = 0xDEAD4BADu * seed, b = 1;
  for (std::size_t i = 0; i < len; ++i) {
    const std::uint32_t t = a + b;
    a = b;
    b = t;
    out[i] = static_cast<std::uint8_t>(t >> 24);
  }
}

TEST(Blake2s, TheRfcsSelfTest) {
  cpdip_fw_blake2s_state grand;
  ASSERT_EQ(cpdip_fw_blake2s_init(&grand, 32, nullptr, 0), CPDIP_FW_OK);
  std::array<std::uint8_t, 1024> in{};
  std::array<std::uint8_t, 32> md{}, key{};
  for (const std::size_t outlen : {16u, 20u, 28u, 32u}) {
    for (const std::size_t inlen : {0u, 3u, 64u, 65u, 255u, 1024u}) {
      SelftestSeq(in.data(), inlen, static_cast<std::uint32_t>(inlen));
      ASSERT_EQ(cpdip_fw_blake2s(md.data(), outlen, nullptr, 0, in.data(), inlen), CPDIP_FW_OK);
      cpdip_fw_blake2s_update(&grand, md.data(), outlen);
      SelftestSeq(key.data(), outlen, static_cast<std::uint32_t>(outlen));
      ASSERT_EQ(cpdip_fw_blake2s(md.data(), outlen, key.data(), outlen, in.data(), inlen),
                CPDIP_FW_OK);
      cpdip_fw_blake2s_update(&grand, md.data(), outlen);
    }
  }
  cpdip_fw_blake2s_final(&grand, md.data());
  EXPECT_EQ(Hex(md.data(), 32), "6a411f08ce25adcdfb02aba641451cec53c598b24f4fc787fbdc88797f4c1dfe");
}

// OpenSSL's BLAKE2SMAC of `msg` under `key`, `size` bytes
std::vector<std::uint8_t> OpenSslMac(const std::vector<std::uint8_t>& key,
                                     const std::vector<std::uint8_t>& msg, std::size_t size) {
  EVP_MAC* mac = EVP_MAC_fetch(nullptr, "BLAKE2SMAC", nullptr);
  EXPECT_NE(mac, nullptr) << "OpenSSL has no BLAKE2SMAC";
  if (mac == nullptr) return {};
  EVP_MAC_CTX* ctx = EVP_MAC_CTX_new(mac);
  OSSL_PARAM params[] = {OSSL_PARAM_construct_size_t(OSSL_MAC_PARAM_SIZE, &size),
                         OSSL_PARAM_construct_end()};
  std::vector<std::uint8_t> out(size);
  std::size_t n = 0;
  const bool ok = EVP_MAC_init(ctx, key.data(), key.size(), params) == 1 &&
                  EVP_MAC_update(ctx, msg.data(), msg.size()) == 1 &&
                  EVP_MAC_final(ctx, out.data(), &n, out.size()) == 1;
  EVP_MAC_CTX_free(ctx);
  EVP_MAC_free(mac);
  EXPECT_TRUE(ok);
  EXPECT_EQ(n, size);
  return out;
}

// 600 seeded cases: keys of 1 to 32 bytes (OpenSSL's MAC takes no empty
// key), messages of 0 to 300 bytes (every block boundary up to 4 blocks
// among them), digests of 8 to 32 bytes; each also fed in random pieces
TEST(Blake2s, OpenSslsKeyedBlake2sOnRandomKeysAndMessages) {
  std::mt19937 rng(7693);
  for (int trial = 0; trial < 600; ++trial) {
    std::vector<std::uint8_t> key(1 + rng() % 32), msg(trial < 300 ? trial : rng() % 301);
    for (auto& b : key) b = static_cast<std::uint8_t>(rng());
    for (auto& b : msg) b = static_cast<std::uint8_t>(rng());
    const std::size_t size = 8 + rng() % 25;
    const std::vector<std::uint8_t> want = OpenSslMac(key, msg, size);
    std::vector<std::uint8_t> got(size), pieces(size);
    ASSERT_EQ(cpdip_fw_blake2s(got.data(), size, key.data(), key.size(), msg.data(), msg.size()),
              CPDIP_FW_OK);
    ASSERT_EQ(Hex(got.data(), size), Hex(want.data(), want.size()))
        << "key " << key.size() << " bytes, message " << msg.size() << " bytes, digest " << size;
    cpdip_fw_blake2s_state s;
    ASSERT_EQ(cpdip_fw_blake2s_init(&s, size, key.data(), key.size()), CPDIP_FW_OK);
    for (std::size_t at = 0; at < msg.size();) {
      const std::size_t n = std::min<std::size_t>(msg.size() - at, rng() % 70);
      cpdip_fw_blake2s_update(&s, msg.data() + at, n);
      at += n;
    }
    cpdip_fw_blake2s_final(&s, pieces.data());
    ASSERT_EQ(got, pieces) << "in pieces, trial " << trial;
  }
}

// a key made ready once gives the keyed digest of every non-empty message
TEST(Blake2s, AKeyMadeReadyOnceGivesTheSameMacs) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<std::uint8_t> key(1 + rng() % 32), msg(1 + rng() % 200);
    for (auto& b : key) b = static_cast<std::uint8_t>(rng());
    for (auto& b : msg) b = static_cast<std::uint8_t>(rng());
    const std::size_t size = 1 + rng() % 32;
    cpdip_fw_blake2s_key k;
    ASSERT_EQ(cpdip_fw_blake2s_key_init(&k, size, key.data(), key.size()), CPDIP_FW_OK);
    std::vector<std::uint8_t> want(size), got(size);
    ASSERT_EQ(cpdip_fw_blake2s(want.data(), size, key.data(), key.size(), msg.data(), msg.size()),
              CPDIP_FW_OK);
    ASSERT_EQ(cpdip_fw_blake2s_keyed(&k, msg.data(), msg.size(), got.data()), CPDIP_FW_OK);
    ASSERT_EQ(got, want) << "trial " << trial;
  }
  cpdip_fw_blake2s_key k;
  std::array<std::uint8_t, 32> key{}, md{};
  EXPECT_EQ(cpdip_fw_blake2s_key_init(&k, 16, key.data(), 0), CPDIP_FW_E_INVALID);
  ASSERT_EQ(cpdip_fw_blake2s_key_init(&k, 16, key.data(), 32), CPDIP_FW_OK);
  EXPECT_EQ(cpdip_fw_blake2s_keyed(&k, key.data(), 0, md.data()), CPDIP_FW_E_INVALID);
}

TEST(Blake2s, LengthsOutOfRangeAreRefused) {
  std::array<std::uint8_t, 33> key{}, md{};
  cpdip_fw_blake2s_state s;
  EXPECT_EQ(cpdip_fw_blake2s_init(&s, 0, nullptr, 0), CPDIP_FW_E_INVALID);
  EXPECT_EQ(cpdip_fw_blake2s_init(&s, 33, nullptr, 0), CPDIP_FW_E_INVALID);
  EXPECT_EQ(cpdip_fw_blake2s_init(&s, 32, key.data(), 33), CPDIP_FW_E_INVALID);
  EXPECT_EQ(cpdip_fw_blake2s_init(&s, 32, nullptr, 16), CPDIP_FW_E_INVALID);
  EXPECT_EQ(cpdip_fw_blake2s(md.data(), 0, nullptr, 0, nullptr, 0), CPDIP_FW_E_INVALID);
}

}  // namespace
