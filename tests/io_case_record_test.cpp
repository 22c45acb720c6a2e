// The flat record of a resolved case that a checkpoint keeps (io/case_record.hpp): keys named
// as --set names them, what does not describe the run left out, and the first difference.
#include "io/case_record.hpp"

#include <gtest/gtest.h>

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
  // a key only one record holds (another engine version's) is no difference
  nlohmann::json c = a;
  c["physics.a_later_option"] = true;
  c.erase("stop.max_mach");
  EXPECT_EQ(first_difference(a, c), "");
  EXPECT_EQ(first_difference(c, a), "");
}
