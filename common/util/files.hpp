// Files the programs write and read, done safely in one place:
//   - NewFile::create: a file this process makes, never one it finds. A name
//     that is a symbolic link (or anything but a regular file) is refused;
//     a regular file of that name (an earlier run's record) is unlinked
//     first, not truncated, so a link planted in the output folder, soft or
//     hard, never lets a write reach another file. Then open(O_CREAT |
//     O_EXCL | O_NOFOLLOW).
//   - write_file_replacing: the whole content to NAME.tmp (a NewFile), then
//     renamed over NAME: a reader sees the old file or the new one.
//   - read_file_bounded: a whole file into memory, refused before parsing
//     when it is larger than a bound the caller states (it reads at most the
//     bound and one byte, so a pipe or /dev/zero cannot grow it either).
// Failures throw FileError, naming the path and why.
#pragma once

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

namespace og {

class FileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The system's reason for errno `err` ("write failed" for 0).
inline std::string errno_text(int err) { return err ? std::strerror(err) : "write failed"; }

// A size in bytes for a message: "1048577 bytes (1.0 MiB)".
inline std::string size_text(std::uintmax_t bytes) {
  char buf[64];
  if (bytes >= (1u << 20)) {
    std::snprintf(buf, sizeof buf, "%ju bytes (%.1f MiB)", bytes, bytes / 1048576.0);
  } else {
    std::snprintf(buf, sizeof buf, "%ju bytes", bytes);
  }
  return buf;
}

// Throws FileError when `path` exists as a symbolic link: a name this process
// is about to create or rename over must not be one.
inline void refuse_symlink(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0 && S_ISLNK(st.st_mode)) {
    throw FileError("'" + path +
                    "' is a symbolic link: refusing to write through it (remove it, or "
                    "choose another output folder)");
  }
}

// A file created by this process, open for writing (owns the descriptor).
class NewFile {
 public:
  NewFile() = default;
  NewFile(const NewFile&) = delete;
  NewFile& operator=(const NewFile&) = delete;
  NewFile(NewFile&& o) noexcept : fd_(std::exchange(o.fd_, -1)), path_(std::move(o.path_)) {}
  NewFile& operator=(NewFile&& o) noexcept {
    if (this != &o) {
      close();
      fd_ = std::exchange(o.fd_, -1);
      path_ = std::move(o.path_);
    }
    return *this;
  }
  ~NewFile() { close(); }

  // Creates `path` (mode 0644 less the umask). Refuses a symbolic link or
  // a non-regular file of that name; unlinks a regular one first.
  static NewFile create(const std::string& path) {
    refuse_symlink(path);
    struct stat st {};
    if (::lstat(path.c_str(), &st) == 0) {
      if (!S_ISREG(st.st_mode)) {
        throw FileError("'" + path + "' exists and is not a regular file: refusing to replace it");
      }
      if (::unlink(path.c_str()) != 0 && errno != ENOENT) {
        throw FileError("cannot replace '" + path + "': " + errno_text(errno));
      }
    }
    NewFile f;
    f.path_ = path;
    f.fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (f.fd_ < 0) {
      const int err = errno;
      // EEXIST: something made the name again between the unlink and the
      // open; ELOOP: it is a symbolic link now
      throw FileError(
          "cannot create '" + path + "': " + errno_text(err) +
          (err == EEXIST || err == ELOOP ? " (the name was made again meanwhile)" : ""));
    }
    return f;
  }

  bool is_open() const { return fd_ >= 0; }
  const std::string& path() const { return path_; }

  // All of `data`; false with errno set when a write fails (part of it may
  // have reached the file).
  bool write_all(std::string_view data) {
    while (!data.empty()) {
      const ssize_t n = ::write(fd_, data.data(), data.size());
      if (n < 0) {
        if (errno == EINTR) continue;
        return false;
      }
      data.remove_prefix(static_cast<std::size_t>(n));
    }
    return true;
  }
  // Cuts the file (this one: by its descriptor, never by its name) to `size` bytes.
  bool truncate(std::uintmax_t size) { return ::ftruncate(fd_, static_cast<off_t>(size)) == 0; }
  // False with errno set when closing reports a failed write.
  bool close() {
    if (fd_ < 0) return true;
    const bool ok = ::close(std::exchange(fd_, -1)) == 0;
    return ok;
  }

 private:
  int fd_ = -1;
  std::string path_;
};

// Writes `content` to `path` atomically: to `path`.tmp (a NewFile), then
// renamed over `path`, which must not be a symbolic link. On failure the old
// file stays as it was and the temporary file is removed.
inline void write_file_replacing(const std::string& path, std::string_view content) {
  refuse_symlink(path);
  const std::string tmp = path + ".tmp";
  NewFile f = NewFile::create(tmp);
  if (!f.write_all(content) || !f.close()) {
    const int err = errno;
    f.close();
    ::unlink(tmp.c_str());
    throw FileError("cannot write '" + tmp + "': " + errno_text(err) + " ('" + path +
                    "' keeps its last complete version)");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw FileError("cannot rename '" + tmp + "' to '" + path + "': " + errno_text(err));
  }
}

// Throws FileError unless `path` (followed if a link) is at most `max_bytes`
// long; for a file a library reads itself. `what` names it ("scenario").
inline void check_file_size(const std::string& path, std::uintmax_t max_bytes,
                            const std::string& what) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    throw FileError(what + " '" + path + "': cannot open file: " + errno_text(errno));
  }
  if (S_ISREG(st.st_mode) && static_cast<std::uintmax_t>(st.st_size) > max_bytes) {
    throw FileError(what + " '" + path + "' is " +
                    size_text(static_cast<std::uintmax_t>(st.st_size)) + ", more than the " +
                    size_text(max_bytes) + " a " + what + " file may hold");
  }
}

// The whole of `path` (followed if a link), refused when it holds more than
// `max_bytes`: by its size before a byte is read, and by what it yields
// (a pipe, a device, a file that grows) once past the bound.
inline std::string read_file_bounded(const std::string& path, std::uintmax_t max_bytes,
                                     const std::string& what) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw FileError(what + " '" + path + "': cannot open file: " + errno_text(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  const std::string bound = size_text(max_bytes) + " a " + what + " file may hold";
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    throw FileError(what + " '" + path + "': cannot read file: " + errno_text(errno));
  }
  if (S_ISDIR(st.st_mode)) throw FileError(what + " '" + path + "' is a directory");
  if (S_ISREG(st.st_mode) && static_cast<std::uintmax_t>(st.st_size) > max_bytes) {
    throw FileError(what + " '" + path + "' is " +
                    size_text(static_cast<std::uintmax_t>(st.st_size)) + ", more than the " +
                    bound);
  }
  std::string text;
  if (S_ISREG(st.st_mode)) text.reserve(static_cast<std::size_t>(st.st_size));
  char buf[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw FileError(what + " '" + path + "': cannot read file: " + errno_text(errno));
    }
    if (n == 0) break;
    text.append(buf, static_cast<std::size_t>(n));
    if (text.size() > max_bytes) {
      throw FileError(what + " '" + path + "' holds more than the " + bound);
    }
  }
  return text;
}

}  // namespace og
