// frame_cache.h — the frame cache of `partsim simulate --cache DIR`: each output frame's
// drawable state (core/frame.h) and trace rows (core/frame_state.h), one checksummed binary
// file per frame, and a text manifest. Frames can then be rendered in any order, by many
// processes, without simulating; every float and double is stored bit for bit.
//
// DIR/manifest          text, "key value" lines (format, partsim version, scene, scene file,
//                       its hash, fps, duration, dt, integrator, seed, frames, size, camera, look,
//                       video settings, key), ending with "crc32 XXXXXXXX" over the lines
//                       before it. What the simulation ran with and what the frames are to be
//                       drawn with: `render --from-cache` and `assemble --cache` take it from
//                       here.
// DIR/frame_NNNNN.state little-endian: a 60-byte header — magic "PSIMFRM\0", u32 format
//                       version, u32 frame index, u64 cache key, u32 encoding (1), u64 packed
//                       size, u64 deflated size, u64 plain size, u32 CRC-32 of the payload,
//                       u32 CRC-32 of the header's first 56 bytes — then the payload: the
//                       frame's scalars and arrays, each array split into byte planes (byte
//                       0 of every element, then byte 1, ...); the planes that compress
//                       (integers; sign, exponent and leading mantissa bytes) deflated with
//                       zlib, then the low mantissa planes (noise to deflate) as they are.
// The writer builds the cache in a hidden folder beside DIR and swaps it in when finished:
// DIR holds the old cache or the new one, never a mix. Any defect found while reading — bad
// magic, version, checksum, size, index, a frame from another cache — is an InputError
// (exit 2) naming the file and what is wrong.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/frame.h"
#include "core/frame_state.h"

namespace partsim {

// 2: the frame's shown boxes and planes (Frame::boxes, Frame::planes) after its spheres.
// 3: each trail layer's `fade` flag after its width (constraint lines are opaque).
// 4: the frame's arrows (Frame::arrows: tail, tip, colour, width) after its planes.
inline constexpr int kFrameCacheFormat = 4;

struct CacheManifest {
  int format = kFrameCacheFormat;
  std::string partsimVersion;
  std::string scene;      // scene name
  std::string sceneFile;  // the scene file's absolute path when the cache was made
  std::string sceneHash;  // 16 hex digits: hash64 of the scene file's bytes
  int fps = 0;
  double duration = 0.0, dt = 0.0;
  std::string integrator;
  std::uint64_t seed = 0;
  int frames = 0;
  int prerollFrames = 0;            // [scene] preroll: frames simulated before frame 0 (0 in a
                                    // manifest that does not record it)
  int width = 0, height = 0;        // the picture size given to simulate (scene or --size); frames
                                    // are drawn at it (the states do not depend on it)
  std::string camera;               // "eye=X,Y,Z target=X,Y,Z up=X,Y,Z fov=F" (for the reader: the
                                    // scene file, hashed, fixes it)
  std::string look;                 // the [render] keys of the look, "drop_shadows=1
                                    // drop_lines=0 drop_line_min_height=0.25 min_splat=1
                                    // motion_blur=1" (informational: the hashed scene file
                                    // fixes them)
  int videoCrf = -1;                // the scene's [video] crf and preset, for `assemble --cache`;
  std::string videoPreset;          // -1 and "" in a manifest that does not record them
  bool videoChroma444 = false;      // [video] chroma = "444"
  std::uint64_t videoMaxBytes = 0;  // [video] max_size (0: none)
  // The overlay flags given to simulate (scene/overlay_spec.h), as (flag, value) pairs: one
  // "overlay_flag --title TEXT" line each; render --from-cache draws them unless it is given
  // overlay flags of its own. Not in the key: the overlay is drawn on the finished pictures.
  std::vector<std::pair<std::string, std::string>> overlayFlags;
  std::uint64_t key = 0;    // hash of everything above that the simulation depends on
  std::uint64_t bytes = 0;  // total size of the frame files (informational)
};

// FNV-1a, 64-bit (continue a hash by passing the previous value as `h`).
std::uint64_t hash64(const void* data, std::size_t size, std::uint64_t h = 0xcbf29ce484222325ull);
std::string hex64(std::uint64_t v);  // 16 lower-case hex digits

// One frame <-> the bytes of its file (header included). decodeFrame checks everything and
// throws InputError "<name>: <what is wrong>"; expectIndex/expectKey < 0 / 0 are not checked.
std::string encodeFrame(const Frame& frame, const TraceRows& rows, std::uint64_t key,
                        int level = 1);
void encodeFrame(const Frame& frame, const TraceRows& rows, std::uint64_t key, std::string& out,
                 int level = 1);  // into `out`, reusing its capacity
void decodeFrame(const std::string& bytes, const std::string& name, Frame& frame, TraceRows& rows,
                 int expectIndex = -1, std::uint64_t expectKey = 0);

std::string cacheFrameName(int index);  // "frame_00042.state"
std::string manifestText(const CacheManifest& m);
CacheManifest parseManifest(const std::string& text, const std::string& name);

class FrameCacheWriter {
 public:
  // `dir` may be missing, empty, or an earlier cache (it is replaced when finished); anything
  // else is an InputError (nothing of the user's is ever deleted). The parent must be writable.
  FrameCacheWriter(std::string dir, CacheManifest manifest);
  ~FrameCacheWriter();  // unfinished: removes the staging folder, `dir` stays as it was
  FrameCacheWriter(const FrameCacheWriter&) = delete;
  FrameCacheWriter& operator=(const FrameCacheWriter&) = delete;

  void write(const Frame& frame, const TraceRows& rows);  // frames 0, 1, 2, ... in order
  void finish();  // writes the manifest and swaps the finished cache in
  std::uint64_t bytes() const { return bytes_; }
  double seconds() const { return seconds_; }  // encoding and writing
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_, staging_;
  CacheManifest manifest_;
  std::string buffer_;  // the encoded frame (its capacity is reused)
  int next_ = 0;
  std::uint64_t bytes_ = 0;
  double seconds_ = 0.0;
  bool finished_ = false;
};

class FrameCacheReader {
 public:
  // Reads and checks DIR/manifest; `flag` (the option that named DIR) is in the messages.
  explicit FrameCacheReader(std::string dir, const std::string& flag = "--from-cache");
  const CacheManifest& manifest() const { return manifest_; }
  const std::string& dir() const { return dir_; }
  std::string framePath(int index) const;
  // Reads the file and checks its header and checksum, without decoding it.
  void verify(int index) const;
  void read(int index, Frame& frame, TraceRows& rows) const;

 private:
  const std::string& readFileBytes(int index) const;
  std::string dir_;
  mutable std::string buffer_;  // the last file read (its capacity is reused)
  CacheManifest manifest_;
};

}  // namespace partsim
