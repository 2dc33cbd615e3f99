// Typed errors shared by every stage. The library throws; only the CLI turns them into messages and
// exit codes (DESIGN.md: 1 the work failed, 2 bad command line, 3 bad input data).
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>

namespace gf {

/// Base of every graspforge error; `exit_code()` is what the CLI returns for it.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message, int exit_code = 1)
      : std::runtime_error(message), exit_code_(exit_code) {}
  int exit_code() const { return exit_code_; }

 private:
  int exit_code_;
};

/// The work could not be done (no grasp found, a solver failed): exit 1.
class WorkError : public Error {
 public:
  explicit WorkError(const std::string& message) : Error(message, 1) {}
};

/// Invalid options or command line: exit 2.
class UsageError : public Error {
 public:
  explicit UsageError(const std::string& message) : Error(message, 2) {}
};

/// A malformed value (a non-rigid transform, bad intrinsics, a mesh without volume) found by a function
/// that is given the value, not the file it came from: exit 3. The function that receives the path
/// turns it into an InputError naming the file (WithJsonErrors does so for JSON readers); one that
/// escapes still exits 3, never 1.
class ValueError : public Error {
 public:
  explicit ValueError(const std::string& message) : Error(message, 3) {}
};

/// Missing, corrupt or inconsistent input data: exit 3. The message is "<file>: <reason>", and `file`
/// is always a file or folder.
class InputError : public Error {
 public:
  InputError(const std::filesystem::path& file, const std::string& reason)
      : Error(file.string() + ": " + reason, 3), file_(file), reason_(reason) {}
  const std::filesystem::path& file() const { return file_; }
  const std::string& reason() const { return reason_; }

 private:
  std::filesystem::path file_;
  std::string reason_;
};

}  // namespace gf
