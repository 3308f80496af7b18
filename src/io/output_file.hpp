#pragma once
/// \file output_file.hpp
/// The one way balcal writes a file, and the register of the files a run reads
/// (docs/reliability.md, "Outputs").
///
/// Every file a command reads is opened through InputFile (or named with register_input()), so
/// every file it writes can be checked against them. Every file a command writes goes through
/// OutputFile (streamed) or write_output_file() (whole text), which
///   - refuse a target that is an input of the same run: compared by device and inode, so a hard
///     link or a symbolic link to an input counts;
///   - refuse to replace a symbolic link, a directory, a device, a fifo or a socket;
///   - write all or nothing: a temporary file in the target's directory, flushed, fsync()ed and
///     renamed over the target only when everything was written.
/// A refusal throws InputError naming the target and the rule (exit 2: bad usage); a failed
/// write throws OutputError naming the file and the system's reason (exit 1).
/// Standard output: commands write their result to standard_output(); finish_stdout() flushes it
/// and throws OutputError("stdout: ...") when a write failed; main() calls it after every command.
///
/// Use, e.g. for a new `-o FILE` option:
///   OutputFile out(path);          // checks the rules, creates the temporary file
///   write_everything(out.stream());
///   out.commit();                  // or destroy it: the target stays as it was

#include <istream>
#include <memory>
#include <ostream>
#include <stdexcept>
#include <string>
#include <string_view>

namespace balcal::app {

/// A failed write or another system failure (exit code 1). what() names the file or stream.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Records `path` as an input of this run (its device and inode; a path that does not exist is
/// ignored). InputFile calls it; call it directly for a file read another way.
void register_input(const std::string& path);

/// Throws InputError (naming `path` and the rule) when `path` may not be written: it is an input
/// of this run, a symbolic link, a directory, a device, a fifo or a socket. A path that does not
/// exist, or a regular file that is no input, passes. Commands call it before long work so a bad
/// target fails at once; OutputFile checks again.
void check_output_target(const std::string& path);

/// A file written whole or not at all (see the file comment).
class OutputFile {
 public:
  /// Checks `path` (check_output_target) and creates the temporary file next to it.
  explicit OutputFile(std::string path);
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  /// Removes the temporary file unless commit() succeeded: the target stays as it was.
  ~OutputFile();

  /// The stream to write into (buffered; errors are kept for commit()).
  [[nodiscard]] std::ostream& stream();
  /// Flushes, fsync()s and closes the temporary file and renames it over the target. Throws
  /// OutputError naming the target when any write failed; InputError when the target became
  /// one that may not be replaced.
  void commit();
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

 private:
  class Buffer;
  std::string path_;
  std::string temp_;
  std::unique_ptr<Buffer> buffer_;
  std::unique_ptr<std::ostream> stream_;
  bool committed_ = false;
};

/// OutputFile for a whole text: writes `text` to `path`, all or nothing.
void write_output_file(const std::string& path, std::string_view text);

/// Standard output for a command's result: a stream writing through std::cout's buffer at once
/// that keeps the reason (errno) of the first failed write for finish_stdout().
[[nodiscard]] std::ostream& standard_output();

/// Flushes standard_output(), std::cout and C's stdout; throws OutputError ("stdout: write
/// failed: REASON") when any write to standard output failed.
void finish_stdout();

/// A file opened for reading, or standard input for "-" (at most once per run). Registers the
/// file as an input. Throws InputError naming the path: a directory ("is a directory"), a path
/// that cannot be opened (with the system's reason), a second "-".
class InputFile {
 public:
  explicit InputFile(const std::string& path);
  [[nodiscard]] std::istream& stream() { return *stream_; }
  /// The name for messages: the path, or "stdin" for "-".
  [[nodiscard]] const std::string& name() const noexcept { return name_; }

 private:
  std::string name_;
  std::unique_ptr<std::istream> file_;
  std::istream* stream_ = nullptr;
};

/// Throws InputError(option, "'-' (standard input) is not accepted here: REASON; give a file")
/// when `path` is "-": the uniform refusal where a file is read more than once.
void refuse_stdin(const std::string& path, const std::string& option, const std::string& reason);

}  // namespace balcal::app
