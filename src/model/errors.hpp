#pragma once
#include <stdexcept>
#include <string>

namespace motopt {

/// Bad user input: a file, key or value that cannot be used. what() is one line that names the
/// file (and line) and the key or element: "FILE:LINE: key 'a.b': problem". The parts are kept as
/// fields, so a caller that adds context (a study's grid, a --set) reads them instead of the text.
/// The CLI prints what() and exits with status 2.
class InputError : public std::runtime_error {
 public:
  /// A message already composed (the fields stay empty except problem() = what()).
  explicit InputError(const std::string& what) : std::runtime_error(what), problem_(what) {}
  /// "FILE[:LINE[:COLUMN]]: key 'KEY': PROBLEM"; line or column 0 = unknown, an empty key is left out.
  InputError(std::string file, int line, std::string key, std::string problem, int column = 0)
      : std::runtime_error(compose(file, line, key, problem, column)), file_(std::move(file)), key_(std::move(key)),
        problem_(std::move(problem)), line_(line) {}

  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& key() const { return key_; }
  const std::string& problem() const { return problem_; }

  static std::string compose(const std::string& file, int line, const std::string& key, const std::string& problem,
                             int column = 0) {
    std::string s = file;
    if (line > 0) s += ":" + std::to_string(line);
    if (line > 0 && column > 0) s += ":" + std::to_string(column);
    if (!key.empty()) s += (s.empty() ? "key '" : ": key '") + key + "'";
    return s + (s.empty() ? "" : ": ") + problem;
  }

 private:
  std::string file_, key_, problem_;
  int line_ = 0;
};

/// A file that is not well-formed TOML (its own FILE:LINE:COLUMN first in what()).
class TomlSyntaxError : public InputError {
 public:
  using InputError::InputError;
};

/// The root link asked of a robot is not one of its links (the case's robot.support_link).
class UnknownRootLink : public InputError {
 public:
  using InputError::InputError;
};

}  // namespace motopt
