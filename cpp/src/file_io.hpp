#pragma once
// Whole-file text I/O shared by the JSON readers and writers (parameter and gait files), with
// errors that name the file. Internal: not installed.
#include <fstream>
#include <sstream>
#include <string>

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

}  // namespace bipedpbc::detail
