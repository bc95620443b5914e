#pragma once
// Reading an input file whole (URDF, sidecar, case, study, state), with one set of errors.
#include <cstddef>
#include <string>

namespace motopt {

/// The whole text of the input file `path`, described as `what` in errors ("URDF file", "file").
/// Throws InputError naming the path when it does not exist, is a folder, a device or a socket,
/// cannot be read, holds more than `max_bytes`, or holds a NUL byte (binary, not text). Regular
/// files and pipes are read (`motopt solve <(…)`); a named pipe nobody writes to reads as empty
/// instead of waiting forever.
std::string read_input_file(const std::string& path, const std::string& what, std::size_t max_bytes);

}  // namespace motopt
