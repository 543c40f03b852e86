#include "thicken/invocation.hpp"
#include <fstream>

namespace thicken {

namespace {

std::vector<std::string>& arguments() {
  static std::vector<std::string> args;
  return args;
}

std::string shell_quoted(const std::string& a) {
  if (!a.empty() && a.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_./=:+,@%") ==
                        std::string::npos)
    return a;
  std::string q = "'";
  for (char c : a) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// The key of a YAML line "  key: value" (PETSc's -options_file_yaml maps key to -key), or "".
std::string yaml_key(std::string line) {
  line = line.substr(0, line.find('#'));
  const auto colon = line.find(':');
  if (colon == std::string::npos) return "";
  std::string key = line.substr(0, colon);
  const auto first = key.find_first_not_of(" \t");
  if (first == std::string::npos) return "";
  key = key.substr(first);
  return key.substr(0, key.find_last_not_of(" \t") + 1);
}

}  // namespace

void record_invocation(int argc, char** argv) { arguments().assign(argv, argv + argc); }

std::string invocation_text() {
  std::string out;
  for (const std::string& a : arguments()) out += (out.empty() ? "" : " ") + shell_quoted(a);
  return out;
}

std::vector<std::string> options_files() {
  std::vector<std::string> files;
  const auto& a = arguments();
  for (std::size_t k = 0; k + 1 < a.size(); ++k)
    if (a[k] == "-options_file_yaml" || a[k] == "-options_file") files.push_back(a[k + 1]);
  return files;
}

std::string options_file_location(const std::string& key) {
  for (const std::string& file : options_files()) {
    std::ifstream in(file);
    int lineno = 0;
    for (std::string line; std::getline(in, line);) {
      ++lineno;
      if (yaml_key(line) == key || yaml_key(line) == "-" + key) return file + ":" + std::to_string(lineno);
    }
  }
  return "";
}

bool on_command_line(const std::string& key) {
  for (const std::string& a : arguments())
    if (a == "-" + key) return true;
  return false;
}

}  // namespace thicken
