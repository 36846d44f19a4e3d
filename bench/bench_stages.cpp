// bench_stages.cpp — one output stage of `partsim render` alone, on frames already rendered:
// the terms of "the sum of its stages run one after another" (scripts/bench-render.sh), and
// the x264 preset row. The frames are read into memory first (not timed), then:
//
//   bench_stages png   <frames-dir> [workers=2]       PngSink as the pipeline uses it
//                                                      (workers, queue 2*workers): push
//                                                      every frame, finish()
//   bench_stages video <frames-dir> [preset=veryfast] [crf=20] [fps=30]
//                                                      VideoSink (libx264, its own thread):
//                                                      push every frame, finish()
// prints one line: "stage=png frames=301 seconds=1.234 cpu=2.3 fps=244.0 kib=95000" (cpu: CPU
// seconds of all threads in the timed part; kib: what it wrote, all files together); video adds
// psnr= (dB, RGB) of the middle frame decoded back against its source, untimed.
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "core/image.h"
#include "io/image_diff.h"
#include "io/png.h"
#include "io/png_sink.h"
#include "io/video_sink.h"

namespace fs = std::filesystem;

namespace {
double processCpuSeconds() {  // all threads of the process, user + system
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: bench_stages png|video <frames-dir> [...]\n");
    return 2;
  }
  const std::string stage = argv[1];
  const fs::path dir = argv[2];
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".png" && e.path().filename().string().rfind("frame_", 0) == 0)
      files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    std::fprintf(stderr, "bench_stages: no frame_*.png in %s\n", dir.c_str());
    return 2;
  }
  std::vector<partsim::Image> frames;
  frames.reserve(files.size());
  for (const auto& f : files) frames.push_back(partsim::readPng(f.string()));

  const fs::path out = fs::temp_directory_path() / ("bench_stages_" + std::to_string(::getpid()));
  fs::create_directories(out);
  partsim::Image keep;
  const double cpu0 = processCpuSeconds();
  const auto t0 = std::chrono::steady_clock::now();
  if (stage == "png") {
    const int workers = argc > 3 ? std::stoi(argv[3]) : 2;
    partsim::PngSink sink(out.string(), workers, 2 * workers);
    for (std::size_t k = 0; k < frames.size(); ++k)
      sink.push(static_cast<int>(k), std::move(frames[k]));
    sink.finish();
  } else if (stage == "video") {
    keep = frames[frames.size() / 2];  // for the PSNR of the middle frame
    partsim::VideoOptions opt;
    if (argc > 3) opt.preset = argv[3];
    if (argc > 4) opt.crf = std::stoi(argv[4]);
    const int fps = argc > 5 ? std::stoi(argv[5]) : 30;
    partsim::VideoSink sink((out / "v.mp4").string(), frames[0].width, frames[0].height, fps, opt);
    for (const auto& f : frames) sink.push(f);
    sink.finish();
  } else {
    std::fprintf(stderr, "bench_stages: unknown stage '%s'\n", stage.c_str());
    return 2;
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu = processCpuSeconds() - cpu0;
  std::uintmax_t bytes = 0;
  for (const auto& e : fs::directory_iterator(out))
    if (e.is_regular_file()) bytes += e.file_size();
  std::string quality;
  if (stage == "video") {  // not timed: decode the middle frame and compare with its source
    partsim::Image decoded;
    partsim::probeVideo((out / "v.mp4").string(), static_cast<int>(frames.size() / 2), &decoded);
    quality = " psnr=" + std::to_string(partsim::compareImages(keep, decoded, 0).psnr);
  }
  fs::remove_all(out);
  std::printf("stage=%s frames=%zu seconds=%.3f cpu=%.3f fps=%.1f kib=%.0f%s\n", stage.c_str(),
              frames.size(), s, cpu, static_cast<double>(frames.size()) / s,
              static_cast<double>(bytes) / 1024.0, quality.c_str());
  return 0;
}
