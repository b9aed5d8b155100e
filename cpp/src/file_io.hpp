#pragma once
// Whole-file text I/O shared by the JSON readers and writers (parameter and gait files), with
// errors that name the file. Files are read as untrusted input: bounded nesting, no duplicate
// keys, errors with line and column, no exception of the JSON library reaching the caller. Files
// are written whole or not at all (a temporary beside the target, renamed into place).
// Internal: not installed.
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

#include <nlohmann/json.hpp>

#include "bipedpbc/errors.hpp"

namespace bipedpbc::detail {

/// Deeper than this is no parameter or gait file (they nest 3 levels).
inline constexpr int kMaxJsonDepth = 64;

/// `text` with every byte outside printable ASCII as \xNN, so a message quoting a file stays
/// valid UTF-8 whatever the file held.
inline std::string printable(const std::string& text) {
  std::string out;
  for (unsigned char ch : text) {
    if (ch >= 0x20 && ch < 0x7f) {
      out += static_cast<char>(ch);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", ch);
      out += buf;
    }
  }
  return out;
}

/// The library's message without its "[json.exception.parse_error.101] " prefix.
inline std::string json_message(const nlohmann::json::exception& e) {
  std::string m = e.what();
  const auto close = m.find("] ");
  if (m.rfind("[json.exception.", 0) == 0 && close != std::string::npos) m.erase(0, close + 2);
  return printable(m);
}

/// parse(text of the file at path); an Error from parse gets the path in front of its message.
inline constexpr std::size_t kMaxFileBytes = std::size_t{16} << 20;  ///< the largest file the readers take

template <class Parse>
auto parse_file(const std::string& path, const char* what, Parse&& parse) {
  if (path.find('\0') != std::string::npos) throw Error(std::string(what) + " path contains a NUL byte");
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
    throw Error(std::string("cannot read ") + what + " '" + printable(path) + "': it is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw Error(std::string("cannot open ") + what + " '" + printable(path) + "': " + std::strerror(errno));
  // Read at most kMaxFileBytes (+1 to tell a longer input): /dev/zero or a huge file is refused,
  // not read until memory runs out. Descriptions and gaits are a few kilobytes.
  std::string text;
  char chunk[1 << 16];
  while (text.size() <= kMaxFileBytes && in.read(chunk, sizeof chunk).gcount() > 0)
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
  if (in.bad()) throw Error(std::string("cannot read ") + what + " '" + printable(path) + "'");
  if (text.size() > kMaxFileBytes)
    throw Error(std::string("cannot read ") + what + " '" + printable(path) + "': it is larger than " +
                std::to_string(kMaxFileBytes >> 20) + " MiB (not a bipedpbc file)");
  try {
    return parse(text);
  } catch (const Error& e) {
    throw Error("'" + printable(path) + "': " + e.what());
  }
}

/// Writes `text` to `path` whole: into a temporary in the same directory, flushed and closed
/// with every error checked, then renamed over the target (atomic on POSIX). On failure the old
/// file is untouched and the temporary removed.
inline void write_file(const std::string& path, const std::string& text, const char* what) {
  if (path.find('\0') != std::string::npos) throw Error(std::string(what) + " path contains a NUL byte");
  // A device or pipe (e.g. /dev/stdout) is written in place: renaming over it would replace it.
  struct stat st {};
  const bool special = ::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode);
  const std::string tmp = special ? path : path + ".tmp" + std::to_string(::getpid());
  auto fail = [&](const char* how) {
    const int err = errno;
    if (!special) std::remove(tmp.c_str());
    throw Error(std::string("cannot write ") + what + " '" + printable(path) + "': " + how +
                (err ? std::string(" (") + std::strerror(err) + ")" : std::string()));
  };
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) fail("cannot create it");
  errno = 0;
  const bool written = std::fwrite(text.data(), 1, text.size(), f) == text.size() && std::fflush(f) == 0 &&
                       (special || ::fsync(::fileno(f)) == 0);
  if (std::fclose(f) != 0 || !written) fail("the write did not complete");
  if (!special && std::rename(tmp.c_str(), path.c_str()) != 0) fail("cannot move it into place");
}

/// The JSON object of a file of kind `what` ("gait file"), checked for its "format" and
/// "version" keys: the header both file kinds share. Refuses nesting deeper than kMaxJsonDepth
/// and duplicate keys, before any of it is used.
inline nlohmann::json parse_document(const std::string& text, const char* what, const char* format, int version) {
  using json = nlohmann::json;
  if (text.size() >= 2 && ((static_cast<unsigned char>(text[0]) == 0xff && static_cast<unsigned char>(text[1]) == 0xfe) ||
                           (static_cast<unsigned char>(text[0]) == 0xfe && static_cast<unsigned char>(text[1]) == 0xff)))
    throw Error(std::string(what) + " is UTF-16; save it as UTF-8");
  std::vector<std::set<std::string>> keys;  // of the objects open at each level
  const json::parser_callback_t check = [&](int depth, json::parse_event_t event, json& parsed) {
    if (depth > kMaxJsonDepth)
      throw Error(std::string(what) + " nests deeper than " + std::to_string(kMaxJsonDepth) + " levels");
    if (event == json::parse_event_t::object_start) keys.emplace_back();
    if (event == json::parse_event_t::object_end && !keys.empty()) keys.pop_back();
    if (event == json::parse_event_t::key && !keys.empty() && !keys.back().insert(parsed.get<std::string>()).second)
      throw Error(std::string(what) + ": duplicate key \"" + printable(parsed.get<std::string>()) + "\"");
    return true;
  };
  json j;
  try {
    j = json::parse(text, check);
  } catch (const json::exception& e) {
    throw Error(std::string(what) + " is not valid JSON: " + json_message(e));
  }
  if (!j.is_object()) throw Error(std::string(what) + " must hold a JSON object");
  if (!j.contains("format") || !j["format"].is_string() || j["format"].get<std::string>() != format)
    throw Error(std::string(what) + ": \"format\" must be \"" + format + "\"");
  // An integer in the JSON sense, compared without narrowing: 4294967297 is not version 1.
  const json& v = j.contains("version") ? j["version"] : json();
  const bool known = (v.is_number_unsigned() && v.get<std::uint64_t>() == static_cast<std::uint64_t>(version)) ||
                     (v.is_number_integer() && !v.is_number_unsigned() && v.get<std::int64_t>() == version);
  if (!known)
    throw Error(std::string(what) + ": unsupported \"version\" (this library reads version " +
                std::to_string(version) + ")");
  return j;
}

/// Runs `read` on the document, turning any type error of the JSON library into an Error that
/// names the file kind (the readers check types themselves; this is the net under them).
template <class Read>
auto read_document(const char* what, Read&& read) {
  try {
    return read();
  } catch (const nlohmann::json::exception& e) {
    throw Error(std::string(what) + ": " + json_message(e));
  }
}

}  // namespace bipedpbc::detail
