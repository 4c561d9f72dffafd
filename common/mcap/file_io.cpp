#include "mcap/file_io.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace blf::mcap {

FileSink::FileSink(const std::string& path) : path_(path), f_(std::fopen(path.c_str(), "wb")) {
  if (f_ == nullptr) fail("cannot create");
}

FileSink::~FileSink() {
  if (f_ != nullptr) std::fclose(f_);
}

void FileSink::fail(const char* what) const {
  throw McapError(offset_, std::string(what) + " '" + path_ + "': " + std::strerror(errno));
}

void FileSink::write(ByteSpan bytes) {
  if (bytes.empty()) return;
  if (f_ == nullptr) throw McapError(offset_, "write to a closed file '" + path_ + "'");
  if (std::fwrite(bytes.data(), 1, bytes.size(), f_) != bytes.size()) fail("cannot write");
  crc_.update(bytes);
  offset_ += bytes.size();
}

void FileSink::flush() {
  if (std::fflush(f_) != 0) fail("cannot flush");
}

void FileSink::sync() {
  if (f_ == nullptr) return;
  if (std::fflush(f_) != 0) fail("cannot flush");
  if (::fsync(::fileno(f_)) != 0) fail("cannot fsync");
}

void FileSink::close() {
  if (f_ == nullptr) return;
  sync();
  std::FILE* f = f_;
  f_ = nullptr;
  if (std::fclose(f) != 0) fail("cannot close");
}

Bytes Source::read_range(std::uint64_t offset, std::uint64_t n, const char* what) const {
  if (offset > size() || n > size() - offset)
    throw McapError(offset, std::string("truncated file: ") + what + " needs " + std::to_string(n) +
                                " bytes but the file ends at " + std::to_string(size()));
  Bytes out(static_cast<std::size_t>(n));
  read(offset, out.size(), out.data());
  return out;
}

namespace {

class FileSource : public Source {
 public:
  explicit FileSource(const std::string& path)
      : path_(path), fd_(::open(path.c_str(), O_RDONLY | O_CLOEXEC)) {
    if (fd_ < 0) throw McapError(0, "cannot open '" + path + "': " + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
      ::close(fd_);
      throw McapError(0, "'" + path + "' is not a regular file");
    }
    size_ = static_cast<std::uint64_t>(st.st_size);
  }
  ~FileSource() override { ::close(fd_); }
  FileSource(const FileSource&) = delete;
  FileSource& operator=(const FileSource&) = delete;
  std::uint64_t size() const override { return size_; }
  void read(std::uint64_t offset, std::size_t n, std::uint8_t* dst) const override {
    std::size_t done = 0;
    while (done < n) {
      const ssize_t r = ::pread(fd_, dst + done, n - done, static_cast<off_t>(offset + done));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0)
        throw McapError(offset + done,
                        "cannot read '" + path_ +
                            "': " + (r == 0 ? "unexpected end of file" : std::strerror(errno)));
      done += static_cast<std::size_t>(r);
    }
  }

 private:
  std::string path_;
  int fd_;
  std::uint64_t size_ = 0;
};

class MemorySource : public Source {
 public:
  explicit MemorySource(ByteSpan b) : b_(b) {}
  std::uint64_t size() const override { return b_.size(); }
  void read(std::uint64_t offset, std::size_t n, std::uint8_t* dst) const override {
    if (n > 0) std::memcpy(dst, b_.data() + offset, n);
  }

 private:
  ByteSpan b_;
};

}  // namespace

std::unique_ptr<Source> open_file_source(const std::string& path) {
  return std::make_unique<FileSource>(path);
}

std::unique_ptr<Source> memory_source(ByteSpan bytes) {
  return std::make_unique<MemorySource>(bytes);
}

}  // namespace blf::mcap
