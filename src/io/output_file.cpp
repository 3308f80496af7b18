/// \file output_file.cpp
/// The rules of output_file.hpp: inputs by device and inode, no link/device/fifo/directory
/// replaced, all-or-nothing writes through a temporary file, checked standard output.

#include "io/output_file.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <mutex>
#include <streambuf>
#include <utility>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "io/input_error.hpp"

namespace balcal::app {
namespace {

struct InputId {
  dev_t device;
  ino_t inode;
  std::string path;
};

struct Register {
  std::mutex mutex;
  std::vector<InputId> inputs;
  bool stdin_taken = false;
};

Register& run_register() {
  static Register r;
  return r;
}

std::string reason(int error) { return error != 0 ? std::strerror(error) : "unknown error"; }

/// The directory of `path` ("." when it has none), for the temporary file and its fsync.
std::string directory_of(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

}  // namespace

void register_input(const std::string& path) {
  struct stat st {};
  if (path.empty() || ::stat(path.c_str(), &st) != 0) return;
  Register& r = run_register();
  const std::lock_guard lock(r.mutex);
  r.inputs.push_back({st.st_dev, st.st_ino, path});
}

void check_output_target(const std::string& path) {
  if (path.empty()) throw InputError("output", 0, "", "empty file name");
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return;  // a new file
  const auto refuse = [&path](const std::string& rule) {
    throw InputError(path, 0, "", "refused as output: " + rule);
  };
  if (S_ISLNK(st.st_mode))
    refuse(
        "it is a symbolic link; balcal never replaces a link (name the file it points to, or "
        "another file)");
  if (S_ISDIR(st.st_mode)) refuse("it is a directory; give a file name");
  if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode))
    refuse("it is a device; balcal writes only regular files (omit the option to write to stdout)");
  if (S_ISFIFO(st.st_mode))
    refuse("it is a fifo; balcal writes only regular files (omit the option to write to stdout)");
  if (!S_ISREG(st.st_mode)) refuse("it is not a regular file");
  Register& r = run_register();
  const std::lock_guard lock(r.mutex);
  for (const InputId& input : r.inputs) {
    if (input.device == st.st_dev && input.inode == st.st_ino) {
      refuse(input.path == path ? "it is an input of this run; give another output file"
                                : "it is an input of this run (the same file as " + input.path +
                                      "); give another output file");
    }
  }
}

/// A std::streambuf over a file descriptor: 64 KiB buffer, the first error (errno) kept.
class FdBuffer : public std::streambuf {
 public:
  explicit FdBuffer(int fd) : fd_(fd), data_(1 << 16) {
    setp(data_.data(), data_.data() + data_.size());
  }
  FdBuffer(const FdBuffer&) = delete;
  FdBuffer& operator=(const FdBuffer&) = delete;

  /// Writes what is buffered; false when this or an earlier write failed.
  bool drain() {
    const char* p = pbase();
    std::size_t left = static_cast<std::size_t>(pptr() - pbase());
    while (left > 0 && error_ == 0) {
      const ssize_t n = ::write(fd_, p, left);
      if (n < 0) {
        if (errno == EINTR) continue;
        error_ = errno;
        break;
      }
      p += n;
      left -= static_cast<std::size_t>(n);
    }
    setp(data_.data(), data_.data() + data_.size());
    return error_ == 0;
  }
  [[nodiscard]] int fd() const noexcept { return fd_; }
  [[nodiscard]] int error() const noexcept { return error_; }
  void set_error(int e) noexcept {
    if (error_ == 0) error_ = e;
  }

 protected:
  int_type overflow(int_type c) override {
    if (!drain()) return traits_type::eof();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  int sync() override { return drain() ? 0 : -1; }

 private:
  int fd_;
  std::vector<char> data_;
  int error_ = 0;
};

/// The temporary file of an OutputFile: owns its descriptor.
class OutputFile::Buffer : public FdBuffer {
 public:
  using FdBuffer::FdBuffer;
  ~Buffer() override {
    if (open_) ::close(fd());
  }
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;

  /// Writes what is buffered, fsync()s and closes; 0 or the first errno seen.
  int finish() {
    drain();
    if (error() == 0 && ::fsync(fd()) != 0) set_error(errno);
    if (::close(fd()) != 0) set_error(errno);
    open_ = false;
    return error();
  }

 private:
  bool open_ = true;
};

namespace {

/// Forwards every write to std::cout's buffer at once (whatever it is: stdout's, or a test's
/// capture) and keeps the errno of the first write that failed, before anything overwrites it.
class CheckedForwardBuffer : public std::streambuf {
 public:
  [[nodiscard]] int error() const noexcept { return error_; }
  [[nodiscard]] bool failed() const noexcept { return failed_; }

 protected:
  int_type overflow(int_type c) override {
    if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
    errno = 0;
    if (traits_type::eq_int_type(target()->sputc(traits_type::to_char_type(c)),
                                 traits_type::eof())) {
      fail();
      return traits_type::eof();
    }
    return c;
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    errno = 0;
    const std::streamsize written = target()->sputn(s, n);
    if (written != n) fail();
    return written;
  }
  int sync() override {
    errno = 0;
    if (target()->pubsync() != 0) {
      fail();
      return -1;
    }
    return 0;
  }

 private:
  static std::streambuf* target() { return std::cout.rdbuf(); }
  void fail() noexcept {
    if (!failed_) error_ = errno;
    failed_ = true;
  }
  int error_ = 0;
  bool failed_ = false;
};

struct StandardOutput {
  CheckedForwardBuffer buffer;
  std::ostream stream{&buffer};
};

StandardOutput& standard_output_state() {
  static StandardOutput s;
  return s;
}

}  // namespace

std::ostream& standard_output() { return standard_output_state().stream; }

OutputFile::OutputFile(std::string path) : path_(std::move(path)) {
  check_output_target(path_);
  std::string pattern = path_ + ".tmp.XXXXXX";
  const int fd = ::mkstemp(pattern.data());
  if (fd < 0) {
    throw OutputError(path_ + ": cannot create a temporary file in " + directory_of(path_) + ": " +
                      reason(errno));
  }
  temp_ = pattern;
  // mkstemp makes 0600; a replaced file keeps its mode, a new one gets 0666 less the umask.
  struct stat st {};
  mode_t mode = 0;
  if (::stat(path_.c_str(), &st) == 0) {
    mode = st.st_mode & 07777;
  } else {
    const mode_t mask = ::umask(0);
    ::umask(mask);
    mode = 0666 & ~mask;
  }
  (void)::fchmod(fd, mode);
  buffer_ = std::make_unique<Buffer>(fd);
  stream_ = std::make_unique<std::ostream>(buffer_.get());
}

OutputFile::~OutputFile() {
  if (!committed_ && !temp_.empty()) {
    stream_.reset();
    buffer_.reset();  // closes the descriptor
    ::unlink(temp_.c_str());
  }
}

std::ostream& OutputFile::stream() { return *stream_; }

void OutputFile::commit() {
  stream_->flush();
  const int error = buffer_->finish();
  if (error != 0 || !*stream_)
    throw OutputError(path_ + ": write failed: " + reason(error != 0 ? error : EIO));
  check_output_target(path_);  // the target may have changed while the output was made
  if (::rename(temp_.c_str(), path_.c_str()) != 0)
    throw OutputError(path_ + ": cannot replace it: " + reason(errno));
  committed_ = true;
  // The rename itself made durable: best effort (some file systems refuse fsync on directories).
  const int dir = ::open(directory_of(path_).c_str(), O_RDONLY | O_DIRECTORY);
  if (dir >= 0) {
    (void)::fsync(dir);
    ::close(dir);
  }
}

void write_output_file(const std::string& path, std::string_view text) {
  OutputFile out(path);
  out.stream().write(text.data(), static_cast<std::streamsize>(text.size()));
  out.commit();
}

void finish_stdout() {
  StandardOutput& out = standard_output_state();
  out.stream.flush();
  if (out.buffer.failed() || !out.stream) {
    const int e = out.buffer.error();
    throw OutputError("stdout: write failed: " + reason(e != 0 ? e : EIO));
  }
  errno = 0;
  std::cout.flush();
  const int cout_errno = errno;
  const bool cout_ok = static_cast<bool>(std::cout);
  errno = 0;
  const bool stdio_ok = std::fflush(stdout) == 0 && std::ferror(stdout) == 0;
  const int stdio_errno = errno;
  if (cout_ok && stdio_ok) return;
  const int error = stdio_errno != 0 ? stdio_errno : cout_errno;
  std::clearerr(stdout);
  std::cout.clear();
  throw OutputError("stdout: write failed: " + reason(error != 0 ? error : EIO));
}

InputFile::InputFile(const std::string& path) : name_(path) {
  if (path == "-") {
    Register& r = run_register();
    const std::lock_guard lock(r.mutex);
    if (r.stdin_taken)
      throw InputError("-", 0, "", "standard input is read only once per run; give a file");
    r.stdin_taken = true;
    name_ = "stdin";
    stream_ = &std::cin;
    return;
  }
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
    throw InputError(path, 0, "", "is a directory, not a file");
  errno = 0;
  auto file = std::make_unique<std::ifstream>(path, std::ios::binary);
  if (!*file) throw InputError(path, 0, "", "cannot open the file for reading: " + reason(errno));
  register_input(path);
  file_ = std::move(file);
  stream_ = file_.get();
}

void refuse_stdin(const std::string& path, const std::string& option, const std::string& why) {
  if (path == "-")
    throw InputError(option, 0, "",
                     "'-' (standard input) is not accepted here: " + why + "; give a file");
}

}  // namespace balcal::app
