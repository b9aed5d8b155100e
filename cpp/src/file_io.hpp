#pragma once
// Whole-file text I/O shared by the JSON readers and writers (parameter and gait files), with
// errors that name the file. Internal: not installed.
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "bipedpbc/errors.hpp"

namespace bipedpbc::detail {

/// parse(text of the file at path); an Error from parse gets the path in front of its message.
template <class Parse>
auto parse_file(const std::string& path, const char* what, Parse&& parse) {
  std::ifstream in(path);
  if (!in) throw Error(std::string("cannot open ") + what + " '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    return parse(ss.str());
  } catch (const Error& e) {
    throw Error("'" + path + "': " + e.what());
  }
}

inline void write_file(const std::string& path, const std::string& text, const char* what) {
  std::ofstream out(path);
  if (!out) throw Error(std::string("cannot write ") + what + " '" + path + "'");
  out << text;
}

/// The JSON object of a file of kind `what` ("gait file"), checked for its "format" and
/// "version" keys: the header both file kinds share.
inline nlohmann::json parse_document(const std::string& text, const char* what, const char* format, int version) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw Error(std::string(what) + " is not valid JSON: " + e.what());
  }
  if (!j.is_object()) throw Error(std::string(what) + " must hold a JSON object");
  if (j.value("format", std::string()) != format)
    throw Error(std::string(what) + ": \"format\" must be \"" + format + "\"");
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != version)
    throw Error(std::string(what) + ": unsupported \"version\" (this library reads version " +
                std::to_string(version) + ")");
  return j;
}

}  // namespace bipedpbc::detail
