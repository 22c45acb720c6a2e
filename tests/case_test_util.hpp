#pragma once
// Helpers shared by the tests that write case files and check error messages.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "io/case_file.hpp"

namespace case_test {

// Writes `text` to <build>/test-tmp/<suite>/<name>.toml and returns the path.
inline std::string write_case(const std::string& suite, const std::string& name,
                              const std::string& text) {
  const std::filesystem::path dir = std::filesystem::path(PFSPH_BINARY_DIR) / "test-tmp" / suite;
  std::filesystem::create_directories(dir);
  const std::filesystem::path p = dir / (name + ".toml");
  std::ofstream(p) << text;
  return p.string();
}

// 1-based line of the first line containing `needle`.
inline int line_of(const std::string& text, const std::string& needle) {
  const auto pos = text.find(needle);
  EXPECT_NE(pos, std::string::npos) << needle;
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + pos, '\n'));
}

inline std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return text.replace(pos, from.size(), to);
}

// The message of the CaseError that loading `path` raises (a test failure if none).
inline std::string error_of(const std::string& path,
                            const std::vector<std::string>& overrides = {}) {
  try {
    pfsph::load_case(path, overrides);
  } catch (const pfsph::CaseError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no CaseError for " << path;
  return "";
}

// A fracture case (dx = 2e-4 m): width 40 dx (periodic x), length 30 dx, b = 10 dx, extra
// [body.fracture] lines in `fracture`, domain z from -zpad to b + zpad and y from -2 mm - ypad
// to 8 mm + ypad; `extra_body`: tables after the fracture (another body, an [[inflow]]).
inline std::string fracture_case(const std::string& fracture, double zpad = 2e-3, double ypad = 0,
                                 const std::string& extra_body = "") {
  return fmt::format(R"(
[domain]
lo = [0.0, {ylo}, {zlo}]
hi = [8.0e-3, {yhi}, {zhi}]
periodic = [true, false, false]
[particles]
dx = 2.0e-4
h = 6.84e-4
[fluid]
c = 2.5
[time]
end = 1e-3
[[material]]
name = "rock"
[[body]]
name = "frac"
kind = "solid"
shape = "fracture"
material = "rock"
[body.fracture]
origin = [0.0, 0.0, 0.0]
width = 8.0e-3
length = 6.0e-3
aperture = 2.0e-3
{fracture}
{extra}
)",
                     fmt::arg("ylo", -2e-3 - ypad), fmt::arg("yhi", 8e-3 + ypad),
                     fmt::arg("zlo", -zpad), fmt::arg("zhi", 2e-3 + zpad),
                     fmt::arg("fracture", fracture), fmt::arg("extra", extra_body));
}

}  // namespace case_test

#define EXPECT_HAS(msg, part) EXPECT_NE((msg).find(part), std::string::npos) << (msg)
