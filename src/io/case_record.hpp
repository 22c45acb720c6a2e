#pragma once
// A run's resolved case as one flat JSON object, for telling whether two loads of a case
// describe the same run: "fluid.c", "run.damping.rate", "body.<name>.radius",
// "material.<name>.s_sf", ... (case_to_json's tables, arrays of named tables by name).
// Left out: what does not describe the run (the case file's path and description, the
// source lines and resolved paths of bodies).
#include <string>

#include <nlohmann/json.hpp>

#include "io/case_config.hpp"

namespace pfsph {

nlohmann::json case_record(const CaseConfig& cfg);

// The record's format: which keys case_to_json writes (some only when set: a schedule,
// pressure_floor, a porous material's keys). Bump it when the engine writes a key it did
// not, or drops one; tests/io_case_record_test.cpp pins the key sets of some shipped cases.
constexpr int kCaseRecordFormat = 1;

// The first key (in key order) whose value differs between two records; "" when there is
// none. With `strict` (records of the same format) a key only one holds is a difference too
// (an optional key given or taken away); otherwise such a key is one another engine version
// added or dropped, and a run continued by that engine is no edit.
std::string first_difference(const nlohmann::json& a, const nlohmann::json& b, bool strict = true);

}  // namespace pfsph
