#include "io/trace.h"

#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>

#include "core/error.h"
#include "core/stopwatch.h"

namespace partsim {
namespace {

void append(std::string& buf, double d) {
  char tmp[32];
  const auto r = std::to_chars(tmp, tmp + sizeof tmp, d, std::chars_format::general, 17);
  buf.append(tmp, r.ptr);
}

}  // namespace

TraceWriter::TraceWriter(std::string path)
    : path_(std::move(path)), tmp_(path_ + ".partsim-tmp-" + std::to_string(::getpid())) {
  file_ = std::fopen(tmp_.c_str(), "wb");
  if (!file_)
    throw InputError("--trace " + path_ + ": cannot create the trace file (" +
                     std::strerror(errno) + ")");
  buf_ = "t,id,x,y,z,vx,vy,vz\n";
}

TraceWriter::~TraceWriter() {
  if (file_) {
    std::fclose(file_);
    std::remove(tmp_.c_str());
  }
}

void TraceWriter::write(double t, std::size_t n, const std::uint64_t* id, const double* x,
                        const double* v) {
  Stopwatch sw;
  std::string tstr;
  append(tstr, t);
  for (std::size_t i = 0; i < n; ++i) {
    buf_ += tstr;
    buf_ += ',';
    char tmp[24];
    const auto r = std::to_chars(tmp, tmp + sizeof tmp, id[i]);
    buf_.append(tmp, r.ptr);
    for (int k = 0; k < 3; ++k) buf_ += ',', append(buf_, x[3 * i + k]);
    for (int k = 0; k < 3; ++k) buf_ += ',', append(buf_, v[3 * i + k]);
    buf_ += '\n';
    if (buf_.size() > (1u << 20)) {
      if (std::fwrite(buf_.data(), 1, buf_.size(), file_) != buf_.size())
        throw RunError("writing the trace " + path_ + " failed (" + std::strerror(errno) + ")");
      buf_.clear();
    }
  }
  seconds_ += sw.seconds();
}

void TraceWriter::finish() {
  const bool ok = std::fwrite(buf_.data(), 1, buf_.size(), file_) == buf_.size();
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok || !closed || std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp_.c_str());
    throw RunError("writing the trace " + path_ + " failed (" + why + ")");
  }
}

}  // namespace partsim
