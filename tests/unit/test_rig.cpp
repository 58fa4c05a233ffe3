// Rig files: the built-in rig, the round trip through TOML, and every refusal
// with its file, line, key, value and expectation.

#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cpdip/core/error.hpp"
#include "cpdip/ident/rig_update.hpp"
#include "cpdip/io/rig_file.hpp"
#include "cpdip/paper/paper.hpp"

namespace cpdip {
namespace {

// The issue's example rig file, line numbers as written here.
const char* const kGoodRig = R"(name = "test rig"
gravity = 9.80665
[cart]
mass = 1.095
friction = 0.001
[link1]
mass = 0.096
com = 0.160
length = 0.32
inertia = 0.0
friction = 0.000565
[link2]
mass = 0.120
com = 0.150
length = 0.30
inertia = 0.0
friction = 0.000072
)";

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

std::string ErrorOf(const std::string& text) {
  try {
    ParseRig(text, "bad.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(accepted)";
}

bool Rigs(const Rig& a, const Rig& b) {
  return a.name == b.name && a.gravity_m_per_s2 == b.gravity_m_per_s2 &&
         a.cart.mass_kg == b.cart.mass_kg &&
         a.cart.friction_n_s_per_m == b.cart.friction_n_s_per_m &&
         a.link1.mass_kg == b.link1.mass_kg && a.link1.com_m == b.link1.com_m &&
         a.link1.length_m == b.link1.length_m && a.link1.inertia_kg_m2 == b.link1.inertia_kg_m2 &&
         a.link1.friction_n_m_s_per_rad == b.link1.friction_n_m_s_per_rad &&
         a.link2.mass_kg == b.link2.mass_kg && a.link2.com_m == b.link2.com_m &&
         a.link2.length_m == b.link2.length_m && a.link2.inertia_kg_m2 == b.link2.inertia_kg_m2 &&
         a.link2.friction_n_m_s_per_rad == b.link2.friction_n_m_s_per_rad &&
         a.friction_model == b.friction_model && a.assumptions == b.assumptions &&
         a.circuit.virtual_capacitance_f == b.circuit.virtual_capacitance_f &&
         a.circuit.m12_h == b.circuit.m12_h && a.circuit.m13_h == b.circuit.m13_h &&
         a.circuit.m23_h == b.circuit.m23_h;
}

TEST(Rig, DefaultIsThePapersRigAndValid) {
  const Rig rig = DefaultRig();
  EXPECT_TRUE(Violations(rig).empty());
  // the numbers of the paper (docs/paper.md table)
  EXPECT_EQ(rig.cart.mass_kg, 1.095);
  EXPECT_EQ(rig.link1.mass_kg, 0.096);
  EXPECT_EQ(rig.link2.mass_kg, 0.120);
  EXPECT_EQ(rig.link1.com_m, 0.160);
  EXPECT_EQ(rig.link2.com_m, 0.150);
  EXPECT_EQ(rig.link1.friction_n_m_s_per_rad, 0.000565);
  EXPECT_EQ(rig.link2.friction_n_m_s_per_rad, 0.000072);
  EXPECT_EQ(rig.cart.friction_n_s_per_m, 0.001);
  EXPECT_EQ(rig.link1.length_m, 0.32);  // docs/paper.md decision
  EXPECT_EQ(rig.friction_model, FrictionModel::kPhysical);
  EXPECT_FALSE(rig.assumptions.empty());
  // Table 2's C2 = 1/(m1 g l1) = 6.6388 F pins g: 9.80665 gives it to the digits printed
  EXPECT_NEAR(1.0 / (rig.link1.mass_kg * rig.gravity_m_per_s2 * rig.link1.com_m), 6.6388, 5e-5);
}

TEST(RigFile, IssueExampleParses) {
  const Rig rig = ParseRig(kGoodRig, "good.toml");
  EXPECT_EQ(rig.name, "test rig");
  EXPECT_EQ(rig.link2.length_m, 0.30);
  EXPECT_EQ(rig.friction_model, FrictionModel::kPhysical);  // optional, default
  EXPECT_TRUE(rig.assumptions.empty());                     // optional, empty
}

TEST(RigFile, FormatThenParseRoundTripsExactly) {
  Rig rig = DefaultRig();
  rig.friction_model = FrictionModel::kPaper;
  rig.link1.inertia_kg_m2 = 1.0 / 3.0;  // needs all 17 digits to come back
  rig.circuit.m13_h = -2.0 / 7.0;
  rig.name = "quotes \" and 'apostrophes' and a \\ backslash";
  for (bool commented : {true, false}) {
    const Rig back = ParseRig(FormatRig(rig, commented), "formatted");
    EXPECT_TRUE(Rigs(rig, back)) << FormatRig(rig, commented);
  }
}

// the encoders' zeros at power-up and the rail: printed, read back, and a
// zero half a turn away refused where half a turn is no whole count
TEST(RigFile, EncoderZerosAndTheRailReadBackAndOddTurnsAreRefused) {
  Rig rig = DefaultRig();
  rig.encoders.link1_zero_hanging = true;
  rig.encoders.link2_zero_hanging = true;
  rig.rail.half_travel_m = 0.75;
  const Rig back = ParseRig(FormatRig(rig), "formatted");
  EXPECT_TRUE(back.encoders.link1_zero_hanging);
  EXPECT_TRUE(back.encoders.link2_zero_hanging);
  EXPECT_EQ(back.rail.half_travel_m, 0.75);
  // (counts per turn: 4 x 1000 and 4 x 3000; link 2 agrees with link 1)
  const std::array<double, 3> z = back.encoders.ZeroCounts();
  EXPECT_EQ(z[1], 2000.0);
  EXPECT_EQ(z[2], 0.0);
  // 1001 lines without quadrature: half a turn is 500.5 counts
  rig.encoders.quadrature = false;
  rig.encoders.link1_counts_per_rev = 1001;
  const std::vector<RigViolation> v = Violations(rig);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].key, "encoders.link1_zero");
  EXPECT_THROW(ParseRig(FormatRig(rig), "odd"), InputError);
}

TEST(RigFile, CommentedOutputDocumentsEveryKey) {
  // undo the comment wrapping: a continuation line starts with "#   "
  const std::string wrapped = FormatRig(DefaultRig(), true);
  std::string text;
  for (std::size_t i = 0; i < wrapped.size(); ++i) {
    if (wrapped.compare(i, 5, "\n#   ") == 0) {
      text += ' ';
      i += 4;
    } else {
      text += wrapped[i];
    }
  }
  for (const SectionSpec& section : RigSchema()) {
    for (const FieldSpec& field : section.fields) {
      EXPECT_NE(text.find(std::string(field.meaning)), std::string::npos) << field.key;
      EXPECT_NE(text.find(DescribeRange(field)), std::string::npos) << field.key;
    }
  }
}

// docs/rig-files.md shows the built-in rig; it must be what `cpdip params` prints
TEST(RigFile, DocumentationShowsTheBuiltInRigAsPrinted) {
  std::ifstream in(std::filesystem::path(CPDIP_SOURCE_DIR) / "docs" / "rig-files.md");
  ASSERT_TRUE(in) << "docs/rig-files.md";
  std::stringstream doc;
  doc << in.rdbuf();
  const std::string text = doc.str();
  const auto begin = text.find("```toml\n");
  ASSERT_NE(begin, std::string::npos);
  const auto end = text.find("```", begin + 8);
  EXPECT_EQ(text.substr(begin + 8, end - begin - 8), FormatRig(DefaultRig(), true))
      << "regenerate the block: scripts/update-rig-doc.sh";
}

struct BadCase {
  const char* what;
  std::string text;
  std::vector<std::string> expected;  // every one must appear in the message
};

TEST(RigFile, EveryBadRigIsRefusedWithFileLineKeyValueAndExpectation) {
  const std::string g = kGoodRig;
  const std::vector<BadCase> cases = {
      {"syntax error",
       Replace(g, "mass = 0.096", "mass = = 0.096"),
       {"bad.toml:7:", "TOML syntax error"}},
      {"unknown root key", "colour = \"red\"\n" + g, {"bad.toml:1:", "unknown key \"colour\""}},
      {"unknown key in a section",
       g + "colour = \"red\"\n",
       {"bad.toml:18:", "unknown key \"link2.colour\""}},
      {"unknown section",
       g + "[link3]\nmass = 1.0\n",
       {"bad.toml:18:", "unknown section \"link3\""}},
      {"misspelt key",
       Replace(g, "com = 0.160", "comm = 0.160"),
       {"bad.toml:8:", "unknown key \"link1.comm\"", "did you mean \"com\"",
        "missing key link1.com"}},
      {"missing key",
       Replace(g, "inertia = 0.0\nfriction = 0.000072", "friction = 0.000072"),
       {"bad.toml:12:", "missing key link2.inertia", "kg m^2"}},
      {"missing section",
       Replace(g, "[cart]\nmass = 1.095\nfriction = 0.001\n", ""),
       {"bad.toml: missing section [cart]"}},
      {"missing name", Replace(g, "name = \"test rig\"\n", ""), {"missing key name"}},
      {"wrong type",
       Replace(g, "mass = 1.095", "mass = \"heavy\""),
       {"bad.toml:4:", "cart.mass = \"heavy\"", "expected a finite number > 0", "got a string"}},
      {"section not a table",
       Replace(g, "[cart]\nmass = 1.095\nfriction = 0.001\n", "cart = 3\n"),
       {"bad.toml:3:", "cart = 3", "expected a table [cart]"}},
      {"infinite",
       Replace(g, "gravity = 9.80665", "gravity = inf"),
       {"bad.toml:2:", "gravity = inf", "non-finite"}},
      {"nan",
       Replace(g, "friction = 0.001", "friction = nan"),
       {"bad.toml:5:", "cart.friction = nan", "non-finite"}},
      {"negative mass",
       Replace(g, "mass = 0.120", "mass = -0.1"),
       {"bad.toml:13:", "link2.mass = -0.1", "> 0 and <= 100 kg", "out of range"}},
      {"zero mass", Replace(g, "mass = 0.096", "mass = 0"), {"bad.toml:7:", "link1.mass = 0"}},
      {"huge gravity",
       Replace(g, "gravity = 9.80665", "gravity = 1e6"),
       {"bad.toml:2:", "gravity = 1000000.0", "<= 100 m/s^2"}},
      {"com beyond length",
       Replace(g, "com = 0.160", "com = 0.5"),
       {"bad.toml:8:", "link1.com = 0.5", "at most link1.length = 0.32 m"}},
      {"balanced link without inertia",
       Replace(g, "com = 0.150", "com = 0.0"),
       {"bad.toml:16:", "link2.inertia = 0", "> 0 kg m^2 when link2.com = 0"}},
      {"bad friction model",
       "friction_model = \"sticky\"\n" + g,
       {"bad.toml:1:", "friction_model = \"sticky\"", "one of \"physical\", \"paper\""}},
      {"empty name",
       Replace(g, "name = \"test rig\"", "name = \"\""),
       {"bad.toml:1:", "name", "a non-empty string"}},
      {"assumption not a string",
       "assumptions = [\"ok\", 3]\n" + g,
       {"bad.toml:1:", "assumptions: item 2 = 3: expected a string, got an integer"}},
      {"boolean for a number",
       Replace(g, "length = 0.30", "length = true"),
       {"bad.toml:15:", "link2.length = true", "got a boolean"}},
  };
  for (const BadCase& c : cases) {
    const std::string message = ErrorOf(c.text);
    for (const std::string& e : c.expected) {
      EXPECT_NE(message.find(e), std::string::npos) << c.what << ": expected \"" << e << "\" in:\n"
                                                    << message;
    }
  }
}

TEST(RigFile, OptionalCircuitSectionTakesThePapersValuesOrIsComplete) {
  EXPECT_EQ(ParseRig(kGoodRig, "good.toml").circuit.m12_h, 0.0514);  // absent: Table 2
  const Rig rig = ParseRig(std::string(kGoodRig) +
                               "[circuit]\nvirtual_capacitance = 1e6\n"
                               "m12 = 0.04\nm13 = 0.0\nm23 = 0.001\n",
                           "c.toml");
  EXPECT_EQ(rig.circuit.m12_h, 0.04);
  EXPECT_EQ(rig.circuit.virtual_capacitance_f, 1e6);
  const std::string partial = ErrorOf(std::string(kGoodRig) + "[circuit]\nm12 = 0.04\n");
  EXPECT_NE(partial.find("bad.toml:18: missing key circuit.m13"), std::string::npos) << partial;
  const std::string zero_c1 = ErrorOf(std::string(kGoodRig) +
                                      "[circuit]\nvirtual_capacitance = 0\n"
                                      "m12 = 0.04\nm13 = 0.0\nm23 = 0.001\n");
  EXPECT_NE(zero_c1.find("circuit.virtual_capacitance = 0"), std::string::npos) << zero_c1;
}

TEST(RigFile, AllProblemsAreReportedAtOnce) {
  std::string text = Replace(kGoodRig, "mass = 0.096", "mass = -1");
  text = Replace(text, "friction = 0.001", "friction = -2");
  const std::string message = ErrorOf(text);
  EXPECT_NE(message.find("link1.mass = -1"), std::string::npos) << message;
  EXPECT_NE(message.find("cart.friction = -2"), std::string::npos) << message;
}

TEST(RigFile, UnreadableFileIsRefused) {
  try {
    LoadRigFile("/nonexistent/rig.toml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/rig.toml: cannot open"), std::string::npos);
  }
}

TEST(RigFile, LoadsFromDisk) {
  const auto path = std::filesystem::temp_directory_path() / "cpdip_test_rig.toml";
  std::ofstream(path) << kGoodRig;
  EXPECT_EQ(LoadRigFile(path).name, "test rig");
  std::filesystem::remove(path);
}

// rigs/paper.toml is the built-in rig, key for key
TEST(RigFiles, PaperTomlIsTheBuiltInRig) {
  const Rig r = LoadRigFile(std::filesystem::path(CPDIP_SOURCE_DIR) / "rigs" / "paper.toml");
  EXPECT_EQ(FormatRig(r, false), FormatRig(DefaultRig(), false));
}

// rigs/identified.toml: its inertias about the pivots, by the closed forms of
// the locked-joint swings, are the paper's identified J1 and J2 (Section 2.3)
TEST(RigFiles, IdentifiedRigHasThePapersInertiasAboutThePivots) {
  const Rig r = LoadRigFile(std::filesystem::path(CPDIP_SOURCE_DIR) / "rigs" / "identified.toml");
  const double m1 = r.link1.mass_kg, l1 = r.link1.com_m, I1 = r.link1.inertia_kg_m2;
  const double m2 = r.link2.mass_kg, l2 = r.link2.com_m, I2 = r.link2.inertia_kg_m2;
  const double lp1 = r.link1.length_m;
  // J2 about the elbow with the bottom link locked; J1 about the bottom pivot
  // with the elbow locked straight
  const double j2 = m2 * l2 * l2 + I2;
  const double j1 = m1 * l1 * l1 + I1 + m2 * (lp1 + l2) * (lp1 + l2) + I2;
  // the file gives link1.length to 9 significant digits and I2 to 3 (exact
  // here: J2 - m2 l2^2 = 0.000272): J1 within 1e-8 relative, J2 to rounding
  EXPECT_NEAR(j1 / paper::kJ1 - 1.0, 0.0, 1e-8);
  EXPECT_NEAR(j2 / paper::kJ2 - 1.0, 0.0, 1e-12);
  // the printed masses and centres of mass are kept; only Lp1 and I2 differ
  const Rig d = DefaultRig();
  EXPECT_EQ(m1, d.link1.mass_kg);
  EXPECT_EQ(l1, d.link1.com_m);
  EXPECT_EQ(m2, d.link2.mass_kg);
  EXPECT_EQ(l2, d.link2.com_m);
  EXPECT_LT(lp1, d.link1.length_m);
  // the identification stage's own locked geometry gives the same pivots' J
  // once its unknown inertia (I1, I2) is added
  const LockedPendulum elbow = LockedGeometry(r, SwingExperiment::kElbowLocked);
  const LockedPendulum bottom = LockedGeometry(r, SwingExperiment::kBottomLocked);
  EXPECT_NEAR(elbow.known_J_kg_m2 + I1, j1, 1e-15);
  EXPECT_NEAR(bottom.known_J_kg_m2 + I2, j2, 1e-15);
  // and the file is IdentifiedRig of the built-in rig, number for number (the
  // file's 9 significant digits of link1.length: within 1e-8 relative)
  const Rig computed = IdentifiedRig(DefaultRig());
  for (const SectionSpec& section : RigSchema()) {
    for (const FieldSpec& field : section.fields) {
      if (field.kind != FieldKind::kNumber) continue;
      const double a = std::get<double>(field.get(r)), b = std::get<double>(field.get(computed));
      EXPECT_NEAR(a, b, 1e-8 * std::max(1.0, std::abs(b))) << QualifiedKey(section, field);
    }
  }
}

TEST(RigFiles, IdentifiedRigRefusesMassesThatCannotGiveTheInertias) {
  Rig heavy = DefaultRig();
  heavy.link2.mass_kg = 0.5;  // m2 l2^2 = 0.01125 > J2
  EXPECT_THROW(IdentifiedRig(heavy), InputError);
  Rig long_com = DefaultRig();
  long_com.link1.com_m = 0.3;
  long_com.link1.length_m = 0.32;  // J1 would need Lp1 < l1
  EXPECT_THROW(IdentifiedRig(long_com), InputError);
}

}  // namespace
}  // namespace cpdip
