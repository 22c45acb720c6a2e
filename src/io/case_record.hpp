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

// The first key (in key order) that both records hold with different values; "" when there
// is none. (A key only one holds is a key another engine version added or dropped: a run
// continued by a newer engine is no edit.)
std::string first_difference(const nlohmann::json& a, const nlohmann::json& b);

}  // namespace pfsph
