#pragma once
#include <stdexcept>
#include <string>

namespace motopt {

/// Bad user input: a file, key or value that cannot be used. The message names the file and the
/// key or element; the CLI prints it on one line and exits with status 2.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace motopt
