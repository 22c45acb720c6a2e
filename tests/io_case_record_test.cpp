// The flat record of a resolved case that a checkpoint keeps (io/case_record.hpp): keys named
// as --set names them, what does not describe the run left out, and the first difference.
#include "io/case_record.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "case_test_util.hpp"
#include "io/case_file.hpp"

using namespace pfsph;

namespace {
std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
}  // namespace

TEST(CaseRecord, KeysAreTheSetKeysAndTheFirstDifferenceIsNamed) {
  const std::string root = std::string(PFSPH_SOURCE_DIR) + "/cases/droplet-flat.toml";
  const nlohmann::json a = case_record(load_case(root));
  // tables flattened, [[body]] and [[material]] by name
  EXPECT_EQ(a.at("fluid.c"), 4.5);
  EXPECT_EQ(a.at("body.droplet.radius"), 5e-4);
  EXPECT_EQ(a.at("material.hydrophobic.s_sf"), 0.0);
  EXPECT_EQ(a.at("run.damping.rate"), 0.0);
  // left out: the file's path and description, the bodies' source lines
  EXPECT_FALSE(a.contains("case.file"));
  EXPECT_FALSE(a.contains("case.description"));
  EXPECT_FALSE(a.contains("body.droplet.source_line"));
  EXPECT_EQ(first_difference(a, a), "");
  // the same case from another path, with another description: the same record
  const std::string text = case_test::replaced(read_text(root), "description = \"",
                                               "description = \"(a copy) ");
  EXPECT_EQ(first_difference(a, case_record(load_case(case_test::write_case("case_record", "copy", text)))), "");
  // a changed value is named, the first in key order
  const nlohmann::json b = case_record(load_case(root, {"fluid.mu=2e-3", "body.droplet.radius=4e-4"}));
  EXPECT_EQ(first_difference(a, b), "body.droplet.radius");
  EXPECT_EQ(first_difference(a, case_record(load_case(root, {"fluid.mu=2e-3"}))), "fluid.mu");
  EXPECT_FALSE(a.contains("case.name"));  // (the file's stem by default: case.toml's on a restart)
  // a key only one record holds: an optional key given or taken away (strict, the same
  // format), or a key of another engine version (not strict)
  nlohmann::json c = a;
  c["physics.a_later_option"] = true;
  c.erase("stop.max_mach");
  EXPECT_EQ(first_difference(a, c), "physics.a_later_option");
  EXPECT_EQ(first_difference(c, a), "physics.a_later_option");
  EXPECT_EQ(first_difference(a, c, /*strict=*/false), "");
  EXPECT_EQ(first_difference(c, a, /*strict=*/false), "");
  const nlohmann::json sched = case_record(load_case(root, {"fluid.mu={ schedule = [[0, 1.296e-3], [1, 2e-3]] }"}));
  EXPECT_EQ(first_difference(a, sched), "fluid.mu_schedule");
}

// The key sets case_record writes for some shipped cases, pinned: a change means a key the
// engine writes or no longer writes, and kCaseRecordFormat must be bumped with it (a restart
// compares the key sets of records of the same format strictly). Update the list below then.
TEST(CaseRecord, KeySetsArePinnedToTheFormat) {
  EXPECT_EQ(kCaseRecordFormat, 1);
  // (FNV-1a of the keys, each followed by a space, in key order)
  struct Pin { const char* file; std::size_t keys; std::uint64_t hash; };
  for (const Pin& pin : {Pin{"droplet-flat", 57, 6186328310033411874ull}, Pin{"droplet-imbibition", 68, 6902716965926247725ull},
                         Pin{"inflow-channel", 76, 5317938284627011178ull}, Pin{"fracture-rough-small", 67, 3155549247351986538ull}}) {
    const nlohmann::json r = case_record(load_case(std::string(PFSPH_SOURCE_DIR) + "/cases/" + pin.file + ".toml"));
    std::string keys;
    for (auto it = r.begin(); it != r.end(); ++it) keys += it.key() + " ";
    std::uint64_t hash = 14695981039346656037ull;
    for (const unsigned char ch : keys) hash = (hash ^ ch) * 1099511628211ull;
    EXPECT_EQ(r.size(), pin.keys) << pin.file << ": " << keys;
    EXPECT_EQ(hash, pin.hash) << pin.file << ": " << keys;
  }
}
