// trace.h — the trace CSV of CONTRACT.md: header `t,id,x,y,z,vx,vy,vz`, one row per
// live particle per output frame, rows of a frame ordered by id, numbers printed with 17
// significant digits (round-trips a double, like %.17g). Written under a temporary name
// and renamed by finish(); destroyed without finish(), it leaves nothing behind.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

namespace partsim {

class TraceWriter {
 public:
  explicit TraceWriter(std::string path);  // throws InputError if the file cannot be created
  ~TraceWriter();
  TraceWriter(const TraceWriter&) = delete;
  TraceWriter& operator=(const TraceWriter&) = delete;

  // n particles; id[n] ascending; x, v: 3 doubles per particle.
  void write(double t, std::size_t n, const std::uint64_t* id, const double* x, const double* v);
  void finish();
  double seconds() const { return seconds_; }

 private:
  std::string path_, tmp_;
  std::FILE* file_ = nullptr;
  std::string buf_;
  double seconds_ = 0.0;
};

}  // namespace partsim
