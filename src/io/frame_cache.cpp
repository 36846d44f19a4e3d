#include "io/frame_cache.h"

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <system_error>
#include <type_traits>

#include "core/error.h"
#include "core/stopwatch.h"
#include "io/atomic_file.h"
#include "io/staging_dir.h"

namespace fs = std::filesystem;

namespace partsim {

static_assert(std::endian::native == std::endian::little,
              "the frame cache stores little-endian bytes as they are in memory");

namespace {

constexpr char kMagic[8] = {'P', 'S', 'I', 'M', 'F', 'R', 'M', '\0'};
constexpr std::size_t kHeaderSize = 60;
constexpr std::uint32_t kEncodingPlanesZlib = 1;
constexpr std::uint32_t kFlagPositionsFromState = 1;  // positions = float(rows.x), omitted
constexpr const char* kManifestMagic = "partsim-frame-cache";

std::uint32_t crc(const void* p, std::size_t n) {
  uLong c = crc32(0L, Z_NULL, 0);
  const auto* b = static_cast<const Bytef*>(p);
  while (n > 0) {  // crc32 takes a uInt length
    const uInt chunk = static_cast<uInt>(std::min<std::size_t>(n, 1u << 30));
    c = crc32(c, b, chunk);
    b += chunk;
    n -= chunk;
  }
  return static_cast<std::uint32_t>(c);
}

void put32(char* p, std::uint32_t v) { std::memcpy(p, &v, 4); }
void put64(char* p, std::uint64_t v) { std::memcpy(p, &v, 8); }
std::uint32_t get32(const char* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}
std::uint64_t get64(const char* p) {
  std::uint64_t v;
  std::memcpy(&v, p, 8);
  return v;
}

// The payload: scalars as they are, arrays as a u64 element count followed by byte planes
// (byte 0 of every element, then byte 1, ...). The high planes of floating-point values
// (sign, exponent, leading mantissa) and integers are alike from element to element and go to
// the deflated stream; the low mantissa bytes are noise that deflate cannot shrink and only
// slows down, so they go to a plain stream stored as it is.
template <class T>
constexpr std::size_t plainPlanes() {
  if constexpr (std::is_same_v<T, double>) return 5;
  if constexpr (std::is_same_v<T, float>) return 2;
  return 0;
}

class PayloadWriter {
 public:
  std::string packed, plain;
  template <class T>
  void scalar(T v) {
    const auto at = packed.size();
    packed.resize(at + sizeof(T));
    std::memcpy(&packed[at], &v, sizeof(T));
  }
  template <class T>
  void array(const std::vector<T>& v) {
    scalar<std::uint64_t>(v.size());
    const std::size_t n = v.size();
    const auto* src = reinterpret_cast<const unsigned char*>(v.data());
    for (std::size_t b = 0; b < sizeof(T); ++b) {
      std::string& to = b < plainPlanes<T>() ? plain : packed;
      const auto at = to.size();
      to.resize(at + n);
      char* dst = &to[at];
      for (std::size_t i = 0; i < n; ++i) dst[i] = static_cast<char>(src[i * sizeof(T) + b]);
    }
  }
  template <class T, std::size_t N>
  void fixed(const std::array<T, N>& a) {
    for (const T& x : a) scalar(x);
  }
};

class PayloadReader {
 public:
  PayloadReader(const std::string& packed, const char* plain, std::size_t plainSize,
                const std::string& name)
      : packed_(packed), plain_(plain), plainSize_(plainSize), name_(name) {}
  template <class T>
  T scalar() {
    need(sizeof(T), packed_.size() - pos_);
    T v;
    std::memcpy(&v, &packed_[pos_], sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  template <class T>
  void array(std::vector<T>& v) {
    const auto n = scalar<std::uint64_t>();
    constexpr std::size_t kPlain = plainPlanes<T>(), kPacked = sizeof(T) - kPlain;
    if (kPacked > 0 && n > (packed_.size() - pos_) / kPacked) bad();
    if (kPlain > 0 && n > (plainSize_ - plainPos_) / kPlain) bad();
    v.resize(n);
    auto* dst = reinterpret_cast<unsigned char*>(v.data());
    for (std::size_t b = 0; b < sizeof(T); ++b) {
      const bool plain = b < kPlain;
      const char* src = plain ? plain_ + plainPos_ : &packed_[pos_];
      for (std::size_t i = 0; i < n; ++i)
        dst[i * sizeof(T) + b] = static_cast<unsigned char>(src[i]);
      (plain ? plainPos_ : pos_) += n;
    }
  }
  template <class T, std::size_t N>
  void fixed(std::array<T, N>& a) {
    for (T& x : a) x = scalar<T>();
  }
  std::uint32_t count(std::size_t minBytesEach) {  // a list length, sanity-checked
    const auto n = scalar<std::uint32_t>();
    if (static_cast<std::uint64_t>(n) * minBytesEach > packed_.size() - pos_) bad();
    return n;
  }
  bool atEnd() const { return pos_ == packed_.size() && plainPos_ == plainSize_; }
  [[noreturn]] void bad() const {
    throw InputError(name_ + ": malformed frame payload (ends early or holds impossible sizes)");
  }

 private:
  void need(std::size_t n, std::size_t left) const {
    if (n > left) bad();
  }
  const std::string& packed_;
  const char* plain_;
  std::size_t plainSize_, plainPos_ = 0, pos_ = 0;
  const std::string& name_;
};

// One deflate and one inflate stream per thread, reset between frames, and scratch buffers
// that keep their capacity: zlib's ~300 KB of state, allocated and freed per frame, would pay
// fresh page faults every frame. (measurements: docs/notes-render-io.md#frame_cachecpp)
struct ZStreams {
  z_stream def{}, inf{};
  int level = -100;
  bool inflating = false;
  std::string packed;
  PayloadWriter writer;
  ~ZStreams() {
    if (level != -100) deflateEnd(&def);
    if (inflating) inflateEnd(&inf);
  }
  z_stream& deflater(int lvl) {
    if (level != lvl) {
      if (level != -100) deflateEnd(&def);
      def = z_stream{};
      if (deflateInit(&def, lvl) != Z_OK) throw RunError("frame cache: deflateInit failed");
      level = lvl;
    } else {
      deflateReset(&def);
    }
    return def;
  }
  z_stream& inflater() {
    if (!inflating) {
      inf = z_stream{};
      if (inflateInit(&inf) != Z_OK) throw RunError("frame cache: inflateInit failed");
      inflating = true;
    } else {
      inflateReset(&inf);
    }
    return inf;
  }
};
ZStreams& zstreams() {
  thread_local ZStreams z;
  return z;
}

bool positionsAreState(const Frame& f, const TraceRows& r) {
  if (f.positions.size() != r.x.size()) return false;
  for (std::size_t i = 0; i < r.x.size(); ++i)
    if (std::bit_cast<std::uint32_t>(static_cast<float>(r.x[i])) !=
        std::bit_cast<std::uint32_t>(f.positions[i]))
      return false;
  return true;
}

struct Header {
  std::uint32_t version = 0, index = 0, encoding = 0, payloadCrc = 0;
  std::uint64_t key = 0, packedSize = 0, deflatedSize = 0, plainSize = 0;
};

// Checks magic, version, header checksum, size and payload checksum (in that order, so the
// message names the first thing wrong), then the index and key when asked.
Header checkHeader(const std::string& bytes, const std::string& name, int expectIndex,
                   std::uint64_t expectKey) {
  if (bytes.size() < kHeaderSize)
    throw InputError(name + ": truncated (" + std::to_string(bytes.size()) +
                     " bytes, shorter than the " + std::to_string(kHeaderSize) + "-byte header)");
  const char* p = bytes.data();
  if (std::memcmp(p, kMagic, sizeof kMagic) != 0)
    throw InputError(name + ": not a partsim frame-cache file (bad magic)");
  Header h;
  h.version = get32(p + 8);
  if (h.version != static_cast<std::uint32_t>(kFrameCacheFormat))
    throw InputError(name + ": frame-cache format version " + std::to_string(h.version) +
                     ", this partsim reads version " + std::to_string(kFrameCacheFormat) +
                     " (re-run partsim simulate --cache)");
  if (crc(p, kHeaderSize - 4) != get32(p + kHeaderSize - 4))
    throw InputError(name + ": header checksum mismatch (the file is corrupt)");
  h.index = get32(p + 12);
  h.key = get64(p + 16);
  h.encoding = get32(p + 24);
  h.packedSize = get64(p + 28);
  h.deflatedSize = get64(p + 36);
  h.plainSize = get64(p + 44);
  h.payloadCrc = get32(p + 52);
  const std::uint64_t limit = std::uint64_t{1} << 40;
  if (h.packedSize > limit || h.deflatedSize > limit || h.plainSize > limit)
    throw InputError(name + ": impossible payload sizes in the header (the file is corrupt)");
  const std::uint64_t want = kHeaderSize + h.deflatedSize + h.plainSize;
  if (bytes.size() < want)
    throw InputError(name + ": truncated (" + std::to_string(bytes.size()) +
                     " bytes, the header says " + std::to_string(want) + ")");
  if (bytes.size() > want)
    throw InputError(name + ": " + std::to_string(bytes.size() - want) +
                     " unexpected bytes after the payload (the file is corrupt)");
  if (crc(p + kHeaderSize, want - kHeaderSize) != h.payloadCrc)
    throw InputError(name + ": payload checksum mismatch (the file is corrupt)");
  if (h.encoding != kEncodingPlanesZlib)
    throw InputError(name + ": unknown payload encoding " + std::to_string(h.encoding));
  if (expectIndex >= 0 && h.index != static_cast<std::uint32_t>(expectIndex))
    throw InputError(name + ": holds frame " + std::to_string(h.index) + ", expected frame " +
                     std::to_string(expectIndex));
  if (expectKey != 0 && h.key != expectKey)
    throw InputError(name + ": belongs to another cache (key " + hex64(h.key) +
                     ", the manifest's is " + hex64(expectKey) + ")");
  return h;
}

// The whole file into `out` (reusing its capacity).
void readAll(const std::string& path, const std::string& missingHint, std::string& out) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr)
    throw InputError(path + ": cannot open (" + std::strerror(errno) + ")" + missingHint);
  out.clear();
  char chunk[1 << 16];
  std::size_t n;
  while ((n = std::fread(chunk, 1, sizeof chunk, f)) > 0) out.append(chunk, n);
  const bool bad = std::ferror(f) != 0;
  std::fclose(f);
  if (bad) throw InputError(path + ": cannot read");
}

std::string readAll(const std::string& path, const std::string& missingHint) {
  std::string out;
  readAll(path, missingHint, out);
  return out;
}

fs::path withoutTrailingSlash(const std::string& dir) {
  fs::path p(dir);
  while (!p.has_filename() && p.has_parent_path() && p != p.root_path()) p = p.parent_path();
  return p;
}

bool looksLikeCache(const fs::path& dir) {
  std::ifstream in(dir / "manifest");
  std::string first;
  return in && std::getline(in, first) && first.rfind(kManifestMagic, 0) == 0;
}

}  // namespace

std::uint64_t hash64(const void* data, std::size_t size, std::uint64_t h) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ull;
  }
  return h;
}

std::string hex64(std::uint64_t v) {
  char b[17];
  std::snprintf(b, sizeof b, "%016" PRIx64, v);
  return b;
}

std::string cacheFrameName(int index) {
  char b[32];
  std::snprintf(b, sizeof b, "frame_%05d.state", index);
  return b;
}

void encodeFrame(const Frame& f, const TraceRows& r, std::uint64_t key, std::string& out,
                 int level) {
  ZStreams& z = zstreams();
  PayloadWriter& w = z.writer;
  w.packed.clear();
  w.plain.clear();
  const bool fromState = positionsAreState(f, r);
  w.scalar<double>(f.time);
  w.scalar<std::int32_t>(f.index);
  w.scalar<std::uint32_t>(fromState ? kFlagPositionsFromState : 0u);
  if (!fromState) w.array(f.positions);
  w.array(f.colors);
  w.array(f.radii);
  w.scalar<std::uint32_t>(static_cast<std::uint32_t>(f.meshes.size()));
  for (const MeshDraw& m : f.meshes) {
    w.array(m.positions);
    w.array(m.indices);
    w.fixed(m.frontColor);
    w.fixed(m.backColor);
  }
  w.scalar<std::uint32_t>(static_cast<std::uint32_t>(f.trails.size()));
  for (const TrailDraw& t : f.trails) {
    w.array(t.points);
    w.array(t.colors);
    w.array(t.offsets);
    w.scalar<float>(t.width);
    w.scalar<std::uint8_t>(t.fade ? 1 : 0);
  }
  w.scalar<std::uint32_t>(static_cast<std::uint32_t>(f.spheres.size()));
  for (const SphereDraw& s : f.spheres) {
    w.fixed(s.center);
    w.scalar<float>(s.radius);
    w.fixed(s.color);
  }
  w.scalar<std::uint32_t>(static_cast<std::uint32_t>(f.boxes.size()));
  for (const BoxDraw& b : f.boxes) {
    w.fixed(b.min);
    w.fixed(b.max);
    w.fixed(b.color);
    w.scalar<float>(b.opacity);
  }
  w.scalar<std::uint32_t>(static_cast<std::uint32_t>(f.planes.size()));
  for (const PlaneDraw& p : f.planes) {
    w.fixed(p.center);
    w.fixed(p.u);
    w.fixed(p.v);
    w.fixed(p.color);
    w.scalar<float>(p.opacity);
  }
  w.scalar<std::uint32_t>(static_cast<std::uint32_t>(f.arrows.size()));
  for (const ArrowDraw& a : f.arrows) {
    w.fixed(a.tail);
    w.fixed(a.tip);
    w.fixed(a.color);
    w.scalar<float>(a.width);
  }
  w.scalar<double>(r.t);
  w.array(r.ids);
  w.array(r.x);
  w.array(r.v);

  const std::string& packed = w.packed;
  z_stream& d = z.deflater(level);
  const uLong bound = deflateBound(&d, static_cast<uLong>(packed.size()));
  out.resize(kHeaderSize + bound);
  d.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(packed.data()));
  d.avail_in = static_cast<uInt>(packed.size());
  d.next_out = reinterpret_cast<Bytef*>(&out[kHeaderSize]);
  d.avail_out = static_cast<uInt>(bound);
  const int rc = deflate(&d, Z_FINISH);
  if (rc != Z_STREAM_END)
    throw RunError("frame cache: deflate failed (zlib error " + std::to_string(rc) + ")");
  const std::uint64_t deflated = d.total_out;
  out.resize(kHeaderSize + deflated);
  out += w.plain;
  char* h = out.data();
  std::memcpy(h, kMagic, sizeof kMagic);
  put32(h + 8, static_cast<std::uint32_t>(kFrameCacheFormat));
  put32(h + 12, static_cast<std::uint32_t>(f.index));
  put64(h + 16, key);
  put32(h + 24, kEncodingPlanesZlib);
  put64(h + 28, packed.size());
  put64(h + 36, deflated);
  put64(h + 44, w.plain.size());
  put32(h + 52, crc(h + kHeaderSize, out.size() - kHeaderSize));
  put32(h + 56, crc(h, kHeaderSize - 4));
}

std::string encodeFrame(const Frame& f, const TraceRows& r, std::uint64_t key, int level) {
  std::string out;
  encodeFrame(f, r, key, out, level);
  return out;
}

void decodeFrame(const std::string& bytes, const std::string& name, Frame& f, TraceRows& r,
                 int expectIndex, std::uint64_t expectKey) {
  const Header h = checkHeader(bytes, name, expectIndex, expectKey);
  if (h.packedSize > 0xffffffffu || h.deflatedSize > 0xffffffffu)
    throw InputError(name + ": payload over 4 GiB (not written by partsim)");
  ZStreams& z = zstreams();
  std::string& packed = z.packed;
  packed.resize(h.packedSize);
  z_stream& d = z.inflater();
  d.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data() + kHeaderSize));
  d.avail_in = static_cast<uInt>(h.deflatedSize);
  d.next_out = reinterpret_cast<Bytef*>(packed.data());
  d.avail_out = static_cast<uInt>(packed.size());
  const int rc = inflate(&d, Z_FINISH);
  if (rc != Z_STREAM_END || d.total_out != h.packedSize || d.avail_in != 0)
    throw InputError(name + ": the payload does not inflate to its recorded size (corrupt)");

  PayloadReader in(packed, bytes.data() + kHeaderSize + h.deflatedSize, h.plainSize, name);
  f.time = in.scalar<double>();
  f.index = in.scalar<std::int32_t>();
  const auto flags = in.scalar<std::uint32_t>();
  if ((flags & ~kFlagPositionsFromState) != 0) in.bad();
  if ((flags & kFlagPositionsFromState) == 0) in.array(f.positions);
  in.array(f.colors);
  in.array(f.radii);
  f.meshes.resize(in.count(8 + 8 + 24));
  for (MeshDraw& m : f.meshes) {
    in.array(m.positions);
    in.array(m.indices);
    in.fixed(m.frontColor);
    in.fixed(m.backColor);
  }
  f.trails.resize(in.count(8 * 3 + 4 + 1));
  for (TrailDraw& t : f.trails) {
    in.array(t.points);
    in.array(t.colors);
    in.array(t.offsets);
    t.width = in.scalar<float>();
    t.fade = in.scalar<std::uint8_t>() != 0;
  }
  f.spheres.resize(in.count(7 * 4));
  for (SphereDraw& s : f.spheres) {
    in.fixed(s.center);
    s.radius = in.scalar<float>();
    in.fixed(s.color);
  }
  f.boxes.resize(in.count(10 * 4));
  for (BoxDraw& b : f.boxes) {
    in.fixed(b.min);
    in.fixed(b.max);
    in.fixed(b.color);
    b.opacity = in.scalar<float>();
  }
  f.planes.resize(in.count(13 * 4));
  for (PlaneDraw& p : f.planes) {
    in.fixed(p.center);
    in.fixed(p.u);
    in.fixed(p.v);
    in.fixed(p.color);
    p.opacity = in.scalar<float>();
  }
  f.arrows.resize(in.count(10 * 4));
  for (ArrowDraw& a : f.arrows) {
    in.fixed(a.tail);
    in.fixed(a.tip);
    in.fixed(a.color);
    a.width = in.scalar<float>();
  }
  r.t = in.scalar<double>();
  in.array(r.ids);
  in.array(r.x);
  in.array(r.v);
  if (!in.atEnd()) in.bad();
  if (r.x.size() != 3 * r.ids.size() || r.v.size() != r.x.size()) in.bad();
  if (flags & kFlagPositionsFromState) {
    f.positions.resize(r.x.size());
    for (std::size_t i = 0; i < r.x.size(); ++i) f.positions[i] = static_cast<float>(r.x[i]);
  }
}

std::string manifestText(const CacheManifest& m) {
  std::ostringstream s;
  char num[64];
  auto dbl = [&](double d) {  // shortest text that reads back exactly
    const auto r = std::to_chars(num, num + sizeof num, d);
    return std::string(num, r.ptr);
  };
  s << kManifestMagic << ' ' << m.format << '\n'
    << "partsim " << m.partsimVersion << '\n'
    << "scene " << m.scene << '\n'
    << "scene_file " << m.sceneFile << '\n'
    << "scene_hash " << m.sceneHash << '\n'
    << "fps " << m.fps << '\n'
    << "duration " << dbl(m.duration) << '\n'
    << "dt " << dbl(m.dt) << '\n'
    << "integrator " << m.integrator << '\n'
    << "seed " << m.seed << '\n'
    << "frames " << m.frames << '\n'
    << "preroll_frames " << m.prerollFrames << '\n'
    << "size " << m.width << 'x' << m.height << '\n'
    << "camera " << m.camera << '\n'
    << "look " << m.look << '\n'
    << "video_crf " << m.videoCrf << '\n'
    << "video_preset " << m.videoPreset << '\n'
    << "video_chroma " << (m.videoChroma444 ? "444" : "420") << '\n'
    << "video_max_size " << m.videoMaxBytes << '\n';
  for (const auto& [flag, value] : m.overlayFlags)
    s << "overlay_flag " << flag << (value.empty() ? "" : " ") << value << '\n';
  s << "key " << hex64(m.key) << '\n' << "bytes " << m.bytes << '\n';
  std::string text = s.str();
  char c[32];
  std::snprintf(c, sizeof c, "crc32 %08x\n", crc(text.data(), text.size()));
  return text + c;
}

CacheManifest parseManifest(const std::string& text, const std::string& name) {
  auto bad = [&](const std::string& what) -> void { throw InputError(name + ": " + what); };
  const auto firstEnd = text.find('\n');
  const std::string first = text.substr(0, firstEnd);
  if (first.rfind(std::string(kManifestMagic) + " ", 0) != 0)
    bad("not a partsim frame-cache manifest (its first line is not \"partsim-frame-cache N\")");
  CacheManifest m;
  m.format = std::atoi(first.c_str() + std::strlen(kManifestMagic) + 1);
  if (m.format != kFrameCacheFormat)
    bad("frame-cache format version " + first.substr(std::strlen(kManifestMagic) + 1) +
        ", this partsim reads version " + std::to_string(kFrameCacheFormat) +
        " (re-run partsim simulate --cache)");
  const auto crcAt = text.rfind("crc32 ");
  if (crcAt == std::string::npos || (crcAt > 0 && text[crcAt - 1] != '\n'))
    bad("truncated (no crc32 line)");
  const unsigned long want = std::strtoul(text.c_str() + crcAt + 6, nullptr, 16);
  if (crc(text.data(), crcAt) != want)
    bad("checksum mismatch (the manifest was modified or is corrupt)");

  std::istringstream in(text.substr(0, crcAt));
  std::string line;
  std::set<std::string> seen;
  while (std::getline(in, line)) {
    const auto sp = line.find(' ');
    const std::string k = line.substr(0, sp),
                      v = sp == std::string::npos ? "" : line.substr(sp + 1);
    seen.insert(k);
    if (k == "partsim")
      m.partsimVersion = v;
    else if (k == "scene")
      m.scene = v;
    else if (k == "scene_file")
      m.sceneFile = v;
    else if (k == "scene_hash")
      m.sceneHash = v;
    else if (k == "fps")
      m.fps = std::atoi(v.c_str());
    else if (k == "duration")
      m.duration = std::strtod(v.c_str(), nullptr);
    else if (k == "dt")
      m.dt = std::strtod(v.c_str(), nullptr);
    else if (k == "integrator")
      m.integrator = v;
    else if (k == "seed")
      m.seed = std::strtoull(v.c_str(), nullptr, 10);
    else if (k == "frames")
      m.frames = std::atoi(v.c_str());
    else if (k == "preroll_frames")
      m.prerollFrames = std::atoi(v.c_str());
    else if (k == "size")
      std::sscanf(v.c_str(), "%dx%d", &m.width, &m.height);
    else if (k == "camera")
      m.camera = v;
    else if (k == "look")
      m.look = v;
    else if (k == "video_crf")
      m.videoCrf = std::atoi(v.c_str());
    else if (k == "video_preset")
      m.videoPreset = v;
    else if (k == "video_chroma")
      m.videoChroma444 = v == "444";
    else if (k == "video_max_size")
      m.videoMaxBytes = std::strtoull(v.c_str(), nullptr, 10);
    else if (k == "overlay_flag") {
      const auto space = v.find(' ');
      m.overlayFlags.emplace_back(v.substr(0, space),
                                  space == std::string::npos ? "" : v.substr(space + 1));
    } else if (k == "key")
      m.key = std::strtoull(v.c_str(), nullptr, 16);
    else if (k == "bytes")
      m.bytes = std::strtoull(v.c_str(), nullptr, 10);
  }
  for (const char* k :
       {"scene", "scene_hash", "fps", "duration", "dt", "integrator", "seed", "frames", "key"})
    if (!seen.count(k)) bad(std::string("missing the line \"") + k + " ...\"");
  if (m.frames < 1) bad("frames must be at least 1");
  return m;
}

// ---- writer ---------------------------------------------------------------------------

FrameCacheWriter::FrameCacheWriter(std::string dir, CacheManifest manifest)
    : manifest_(std::move(manifest)) {
  const fs::path d = withoutTrailingSlash(dir);
  dir_ = d.string();
  const std::string leafName = d.filename().string();
  if (leafName.empty() || leafName == "." || leafName == "..")
    throw InputError("--cache " + dir + ": name a folder of its own (e.g. --cache " +
                     (fs::path(dir) / "cache").string() + ")");
  std::error_code ec;
  if (fs::exists(d, ec)) {
    if (!fs::is_directory(d, ec))
      throw InputError("--cache " + dir_ + ": exists and is not a folder");
    if (!fs::is_empty(d, ec) && !looksLikeCache(d))
      throw InputError("--cache " + dir_ +
                       ": exists and is not a partsim frame cache (no manifest); refusing to "
                       "replace it");
  }
  const fs::path parent = d.has_parent_path() ? d.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  std::string prefix(1, '.');  // (built step by step: GCC 12 warns falsely on "." + string)
  prefix += d.filename().string();
  prefix += ".partsim-staging-";
  removeStaleStaging(parent.string(), prefix);  // left by a killed run (staging_dir.h)
  std::string leaf = prefix;
  leaf += stagingHostTag();
  leaf += '-';
  leaf += std::to_string(::getpid());
  staging_ = (parent / leaf).string();
  fs::remove_all(staging_, ec);
  if (!fs::create_directory(staging_, ec) || ec)
    throw InputError("--cache " + dir_ + ": cannot create " + staging_ + " (" + ec.message() + ")");
}

FrameCacheWriter::~FrameCacheWriter() {
  std::error_code ec;
  if (!staging_.empty()) fs::remove_all(staging_, ec);
}

namespace {
void writeWhole(const std::string& path, const std::string& bytes) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) throw RunError("cannot write '" + path + "': " + errnoText(errno));
  const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  const int err = errno;
  if (std::fclose(f) != 0 || !ok)
    throw RunError("cannot write '" + path + "': " + errnoText(ok ? errno : err));
}
}  // namespace

void FrameCacheWriter::write(const Frame& frame, const TraceRows& rows) {
  Stopwatch sw;
  if (frame.index != next_)
    throw RunError("frame cache: frame " + std::to_string(frame.index) + " written out of order");
  std::string& bytes = buffer_;
  encodeFrame(frame, rows, manifest_.key, bytes);
  writeWhole((fs::path(staging_) / cacheFrameName(next_)).string(), bytes);
  bytes_ += bytes.size();
  ++next_;
  seconds_ += sw.seconds();
}

void FrameCacheWriter::finish() {
  Stopwatch sw;
  if (next_ != manifest_.frames)
    throw RunError("frame cache: " + std::to_string(next_) + " frames written, the manifest says " +
                   std::to_string(manifest_.frames));
  manifest_.bytes = bytes_;
  writeWhole((fs::path(staging_) / "manifest").string(), manifestText(manifest_));
  std::error_code ec;
  if (!fs::exists(dir_, ec)) {
    if (std::rename(staging_.c_str(), dir_.c_str()) != 0)
      throw RunError("cannot move the cache into " + dir_ + ": " + errnoText(errno));
  } else if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, dir_.c_str(), RENAME_EXCHANGE) !=
             0) {
    // No atomic exchange on this file system: move the old cache aside, then the new one in.
    const std::string old = staging_ + "-old";
    if (std::rename(dir_.c_str(), old.c_str()) != 0 ||
        std::rename(staging_.c_str(), dir_.c_str()) != 0)
      throw RunError("cannot replace the cache " + dir_ + ": " + errnoText(errno));
    fs::remove_all(old, ec);
  }
  // After the exchange the staging name holds the old cache (or nothing).
  fs::remove_all(staging_, ec);
  staging_.clear();
  finished_ = true;
  seconds_ += sw.seconds();
}

// ---- reader ---------------------------------------------------------------------------

FrameCacheReader::FrameCacheReader(std::string dir, const std::string& flag)
    : dir_(withoutTrailingSlash(dir).string()) {
  std::error_code ec;
  if (!fs::is_directory(dir_, ec))
    throw InputError(flag + " " + dir_ +
                     ": no such folder (make it with partsim simulate SCENE --cache " + dir_ + ")");
  const std::string name = (fs::path(dir_) / "manifest").string();
  manifest_ = parseManifest(readAll(name, ""), name);
}

std::string FrameCacheReader::framePath(int index) const {
  return (fs::path(dir_) / cacheFrameName(index)).string();
}

const std::string& FrameCacheReader::readFileBytes(int index) const {
  readAll(framePath(index), " (the manifest lists " + std::to_string(manifest_.frames) + " frames)",
          buffer_);
  return buffer_;
}

void FrameCacheReader::verify(int index) const {
  checkHeader(readFileBytes(index), framePath(index), index, manifest_.key);
}

void FrameCacheReader::read(int index, Frame& frame, TraceRows& rows) const {
  decodeFrame(readFileBytes(index), framePath(index), frame, rows, index, manifest_.key);
}

}  // namespace partsim
