#include "io/case_record.hpp"

#include "io/case_file.hpp"

namespace pfsph {

namespace {

void flatten(const nlohmann::json& j, const std::string& key, nlohmann::json& out) {
  if (j.is_object()) {
    for (const auto& [k, v] : j.items()) flatten(v, key.empty() ? k : key + "." + k, out);
    return;
  }
  // (arrays of named tables: [[body]], [[material]], [[inflow]], [[outflow]])
  bool named = j.is_array() && !j.empty();
  for (const auto& e : j)
    if (!e.is_object() || !e.contains("name") || !e["name"].is_string()) named = false;
  if (named) {
    for (const auto& e : j) flatten(e, key + "." + e["name"].get<std::string>(), out);
    return;
  }
  out[key] = j;
}

bool ends_with(const std::string& s, const char* tail) {
  const std::string t(tail);
  return s.size() >= t.size() && s.compare(s.size() - t.size(), t.size(), t) == 0;
}

}  // namespace

nlohmann::json case_record(const CaseConfig& cfg) {
  nlohmann::json flat = nlohmann::json::object();
  flatten(case_to_json(cfg), "", flat);
  for (auto it = flat.begin(); it != flat.end();) {
    const std::string& k = it.key();
    // (the name defaults to the case file's stem, and a restart reads DIR/case.toml)
    const bool aside = k == "case.file" || k == "case.description" || k == "case.name" ||
                       ends_with(k, ".source_line") || ends_with(k, ".resolved");
    it = aside ? flat.erase(it) : std::next(it);
  }
  // (as a checkpoint stores it: doubles read back exactly, invalid UTF-8 replaced)
  return nlohmann::json::parse(flat.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
}

std::string first_difference(const nlohmann::json& a, const nlohmann::json& b, bool strict) {
  // (nlohmann's objects iterate in key order)
  std::string first;
  for (auto it = a.begin(); it != a.end() && first.empty(); ++it)
    if (b.contains(it.key()) ? b[it.key()] != it.value() : strict) first = it.key();
  if (strict)
    for (auto it = b.begin(); it != b.end(); ++it)
      if (!a.contains(it.key()) && (first.empty() || it.key() < first)) {
        first = it.key();
        break;  // (the first of b's own in key order)
      }
  return first;
}

}  // namespace pfsph
