#include "io/video_sink.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/error.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libavutil/pixdesc.h>
#include <libswscale/swscale.h>
}

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "core/error.h"
#include "io/atomic_file.h"
#include "io/libav_util.h"

namespace partsim {

namespace {

constexpr std::size_t kMaxQueuedFrames = 4;

}  // namespace

std::string videoSettingsText(const VideoOptions& o) {
  return "libx264 " + o.preset + " CRF " + std::to_string(o.crf) + (o.chroma444 ? " yuv444p" : "") +
         ", threads=" + std::to_string(o.threads) +
         " lookahead_threads=" + std::to_string(o.lookaheadThreads) + " sliced_threads=0";
}

// ---------------------------------------------------------------------------------------
// VideoSink
// ---------------------------------------------------------------------------------------

struct VideoSink::Impl {
  std::string path, tmp;
  VideoOptions options;
  int width = 0, height = 0, encW = 0, encH = 0, fps = 0;

  AVFormatContext* fmt = nullptr;
  AVCodecContext* enc = nullptr;
  AVStream* stream = nullptr;
  SwsContext* sws = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* pkt = nullptr;
  std::int64_t nextPts = 0;
  std::vector<std::uint8_t> padded;  // encW x encH RGBA when the size is odd
  bool published = false;

  std::thread thread;
  std::mutex m;
  std::condition_variable notEmpty, notFull;
  struct Queued {
    Image image;
    bool moved;  // pushed by move: kept as the spare once encoded
  };
  std::deque<Queued> queue;
  Image spare;  // an encoded frame pushed by move, for takeSpare() (empty when none)
  bool closing = false, stopping = false;
  std::int64_t pushed = 0;
  std::exception_ptr error;
  std::atomic<std::int64_t> encodeNs{0};

  ~Impl() {
    if (thread.joinable()) {
      {
        std::lock_guard<std::mutex> lock(m);
        stopping = true;
        queue.clear();
      }
      notEmpty.notify_all();
      thread.join();
    }
    if (fmt != nullptr) {
      if (fmt->pb != nullptr) avio_closep(&fmt->pb);
      avformat_free_context(fmt);
    }
    avcodec_free_context(&enc);
    sws_freeContext(sws);
    av_frame_free(&frame);
    av_packet_free(&pkt);
    if (!published && !tmp.empty()) removeQuietly(tmp);
  }

  [[noreturn]] void fail(const char* call, int rc) const {
    throw RunError("video '" + path + "': " + call + " failed: " + avErr(rc));
  }
  void check(int rc, const char* call) const {
    if (rc < 0) fail(call, rc);
  }

  void open() {
    quietLibavLogs();
    const std::string url = fileUrl(tmp);
    check(avformat_alloc_output_context2(&fmt, nullptr, "mp4", url.c_str()),
          "avformat_alloc_output_context2(mp4)");

    bool isX264 = true;
    const AVCodec* codec = avcodec_find_encoder_by_name("libx264");
    if (codec == nullptr) {
      isX264 = false;
      codec = avcodec_find_encoder(AV_CODEC_ID_H264);
    }
    if (codec == nullptr) {
      throw RunError("video '" + path + "': no H.264 encoder (libx264) in this FFmpeg build");
    }

    stream = avformat_new_stream(fmt, nullptr);
    if (stream == nullptr) fail("avformat_new_stream", AVERROR(ENOMEM));
    enc = avcodec_alloc_context3(codec);
    if (enc == nullptr) fail("avcodec_alloc_context3", AVERROR(ENOMEM));
    enc->codec_id = codec->id;
    enc->width = encW;
    enc->height = encH;
    enc->time_base = AVRational{1, fps};
    enc->framerate = AVRational{fps, 1};
    enc->sample_aspect_ratio = AVRational{1, 1};
    enc->pix_fmt = options.chroma444 ? AV_PIX_FMT_YUV444P : AV_PIX_FMT_YUV420P;
    enc->color_range = AVCOL_RANGE_MPEG;
    enc->colorspace = AVCOL_SPC_BT709;
    enc->color_primaries = AVCOL_PRI_BT709;
    enc->color_trc = AVCOL_TRC_BT709;
    if ((fmt->oformat->flags & AVFMT_GLOBALHEADER) != 0) enc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    // Frame threads, a fixed count (video_sink.h, "Threads"): libx264 passes thread_count to
    // x264's i_threads and FF_THREAD_FRAME turns sliced threads off.
    enc->thread_count = options.threads;
    enc->thread_type = FF_THREAD_FRAME;
    if (isX264) {
      check(av_opt_set(enc->priv_data, "preset", options.preset.c_str(), 0), "av_opt_set(preset)");
      check(av_opt_set_double(enc->priv_data, "crf", static_cast<double>(options.crf), 0),
            "av_opt_set(crf)");
      const std::string params = "lookahead-threads=" + std::to_string(options.lookaheadThreads);
      check(av_opt_set(enc->priv_data, "x264-params", params.c_str(), 0),
            "av_opt_set(x264-params)");
    }
    {
      const int rc = avcodec_open2(enc, codec, nullptr);
      if (rc < 0) {
        throw RunError("video '" + path + "': avcodec_open2(" + codec->name + ", preset '" +
                       options.preset + "', crf " + std::to_string(options.crf) +
                       ") failed: " + avErr(rc));
      }
    }
    check(avcodec_parameters_from_context(stream->codecpar, enc),
          "avcodec_parameters_from_context");
    stream->time_base = enc->time_base;
    stream->avg_frame_rate = enc->framerate;

    frame = av_frame_alloc();
    pkt = av_packet_alloc();
    if (frame == nullptr || pkt == nullptr) fail("av_frame_alloc", AVERROR(ENOMEM));
    frame->format = enc->pix_fmt;
    frame->width = encW;
    frame->height = encH;
    frame->color_range = enc->color_range;
    frame->colorspace = enc->colorspace;
    frame->color_primaries = enc->color_primaries;
    frame->color_trc = enc->color_trc;
    check(av_frame_get_buffer(frame, 0), "av_frame_get_buffer");

    // RGBA (full range) -> yuv420p (yuv444p) BT.709 limited range, no scaling.
    sws = sws_getContext(encW, encH, AV_PIX_FMT_RGBA, encW, encH, enc->pix_fmt,
                         SWS_BICUBIC | SWS_ACCURATE_RND | SWS_FULL_CHR_H_INP, nullptr, nullptr,
                         nullptr);
    if (sws == nullptr) fail("sws_getContext", AVERROR(EINVAL));
    const int* bt709 = sws_getCoefficients(SWS_CS_ITU709);
    if (sws_setColorspaceDetails(sws, bt709, /*srcRange full*/ 1, bt709, /*dstRange limited*/ 0, 0,
                                 1 << 16, 1 << 16) < 0) {
      fail("sws_setColorspaceDetails(BT.709)", AVERROR(EINVAL));
    }

    {
      const int rc = avio_open(&fmt->pb, url.c_str(), AVIO_FLAG_WRITE);
      if (rc < 0)
        throw RunError("cannot write video '" + path + "': avio_open failed: " + avErr(rc));
    }
    AVDictionary* muxOpts = nullptr;
    av_dict_set(&muxOpts, "movflags", "+faststart", 0);
    const int rc = avformat_write_header(fmt, &muxOpts);
    av_dict_free(&muxOpts);
    check(rc, "avformat_write_header");
  }

  void keepSpare(Image&& img) {
    std::lock_guard<std::mutex> lock(m);
    if (spare.empty()) spare = std::move(img);
  }

  // Checks the frame's size and that the sink takes frames (rethrows the encoder's error).
  void checkPush(const Image& img) {
    if (img.width != width || img.height != height ||
        img.rgba.size() != static_cast<std::size_t>(width) * height * 4) {
      throw RunError("video '" + path + "': frame is " + std::to_string(img.width) + "x" +
                     std::to_string(img.height) + ", expected " + std::to_string(width) + "x" +
                     std::to_string(height));
    }
    std::lock_guard<std::mutex> lock(m);
    if (error) std::rethrow_exception(error);
    if (closing) throw RunError("video '" + path + "': push after finish()");
  }

  // Waits for room in the queue and appends the frame.
  void enqueue(Image&& img, bool moved) {
    std::unique_lock<std::mutex> lock(m);
    notFull.wait(lock, [&] { return error || closing || queue.size() < kMaxQueuedFrames; });
    if (error) std::rethrow_exception(error);
    if (closing) throw RunError("video '" + path + "': push after finish()");
    queue.push_back({std::move(img), moved});
    ++pushed;
    lock.unlock();
    notEmpty.notify_one();
  }

  void sendAndDrain(const AVFrame* f) {
    const char* call = "";
    check(encodeAndMux(enc, fmt, stream, pkt, f, &call), call);
  }

  void encode(const Image& img) {
    const std::uint8_t* src = img.rgba.data();
    int srcStride = width * 4;
    if (encW != width || encH != height) {
      const std::size_t rowBytes = static_cast<std::size_t>(encW) * 4;
      padded.resize(rowBytes * static_cast<std::size_t>(encH));
      for (int y = 0; y < encH; ++y) {
        const std::uint8_t* in = img.pixel(0, std::min(y, height - 1));
        std::uint8_t* out = padded.data() + rowBytes * static_cast<std::size_t>(y);
        std::memcpy(out, in, static_cast<std::size_t>(width) * 4);
        for (int x = width; x < encW; ++x) std::memcpy(out + x * 4, in + (width - 1) * 4, 4);
      }
      src = padded.data();
      srcStride = encW * 4;
    }
    check(av_frame_make_writable(frame), "av_frame_make_writable");
    const std::uint8_t* const srcSlice[1] = {src};
    const int srcStrides[1] = {srcStride};
    if (sws_scale(sws, srcSlice, srcStrides, 0, encH, frame->data, frame->linesize) != encH) {
      fail("sws_scale", AVERROR(EINVAL));
    }
    frame->pts = nextPts++;
    sendAndDrain(frame);
  }

  void flush() {
    sendAndDrain(nullptr);
    check(av_write_trailer(fmt), "av_write_trailer");  // faststart: moves moov to the front
    check(avio_closep(&fmt->pb), "avio_closep");
  }

  void run() {
    try {
      for (;;) {
        Image img;
        bool moved = false;
        {
          std::unique_lock<std::mutex> lock(m);
          notEmpty.wait(lock, [&] { return stopping || closing || !queue.empty(); });
          if (stopping) return;
          if (queue.empty()) break;  // closing and drained
          img = std::move(queue.front().image);
          moved = queue.front().moved;
          queue.pop_front();
        }
        notFull.notify_one();
        const auto t0 = std::chrono::steady_clock::now();
        encode(img);
        encodeNs += std::chrono::duration_cast<std::chrono::nanoseconds>(
                        std::chrono::steady_clock::now() - t0)
                        .count();
        if (moved) keepSpare(std::move(img));
      }
      const auto t0 = std::chrono::steady_clock::now();
      flush();
      encodeNs += std::chrono::duration_cast<std::chrono::nanoseconds>(
                      std::chrono::steady_clock::now() - t0)
                      .count();
    } catch (...) {
      {
        std::lock_guard<std::mutex> lock(m);
        error = std::current_exception();
        queue.clear();
      }
      notFull.notify_all();
    }
  }
};

VideoSink::VideoSink(std::string path, int width, int height, int fps, VideoOptions options)
    : impl_(std::make_unique<Impl>()) {
  if (width <= 0 || height <= 0 || fps <= 0) {
    throw InputError("video '" + path + "': invalid size " + std::to_string(width) + "x" +
                     std::to_string(height) + " or fps " + std::to_string(fps));
  }
  Impl& s = *impl_;
  s.width = width;
  s.height = height;
  s.encW = width + (width & 1);
  s.encH = height + (height & 1);
  s.fps = fps;
  s.options = options;
  s.tmp = tempPathFor(path);
  s.path = std::move(path);
  s.open();  // on a throw, ~Impl frees everything and removes the temporary
  s.thread = std::thread([&s] { s.run(); });
}

VideoSink::~VideoSink() = default;  // ~Impl: stops the thread, frees, removes the temporary

void VideoSink::push(const Image& frame) {
  Impl& s = *impl_;
  s.checkPush(frame);
  s.enqueue(Image(frame), false);  // the copy outside the lock
}

void VideoSink::push(Image&& frame) {
  Impl& s = *impl_;
  s.checkPush(frame);
  s.enqueue(std::move(frame), true);
  frame = Image();  // empty, as documented, whatever a moved-from vector holds
}

bool VideoSink::takeSpare(Image& out) {
  Impl& s = *impl_;
  std::lock_guard<std::mutex> lock(s.m);
  if (s.spare.empty()) return false;
  out = std::move(s.spare);
  s.spare = Image();
  return true;
}

void VideoSink::finish() {
  Impl& s = *impl_;
  if (s.published) return;
  {
    std::lock_guard<std::mutex> lock(s.m);
    if (s.pushed == 0 && !s.error) {
      // An MP4 with an empty track is not a playable video: refuse instead.
      s.error = std::make_exception_ptr(RunError("video '" + s.path + "': no frames were pushed"));
      s.stopping = true;
    }
    s.closing = true;
  }
  s.notEmpty.notify_all();
  if (s.thread.joinable()) s.thread.join();
  if (s.error) {
    if (s.fmt != nullptr && s.fmt->pb != nullptr) avio_closep(&s.fmt->pb);
    removeQuietly(s.tmp);
    std::rethrow_exception(s.error);
  }
  publishFile(s.tmp, s.path);  // RunError (temporary removed) on failure
  s.published = true;
}

double VideoSink::encodeSeconds() const {
  return static_cast<double>(impl_->encodeNs.load()) * 1e-9;
}

const VideoOptions& VideoSink::options() const { return impl_->options; }

// ---------------------------------------------------------------------------------------
// probeVideo
// ---------------------------------------------------------------------------------------

namespace {

std::uint64_t readBigEndian(const unsigned char* p, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v = (v << 8) | p[i];
  return v;
}

// Walks the top-level ISO-BMFF boxes: true when 'moov' comes before any 'mdat'.
bool moovBeforeMdat(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    const int err = errno;
    throw InputError("cannot read video '" + path + "': " + errnoText(err));
  }
  long long moov = -1, mdat = -1;
  long long pos = 0;
  for (;;) {
    unsigned char hdr[16];
    if (std::fseek(f, static_cast<long>(pos), SEEK_SET) != 0) break;
    if (std::fread(hdr, 1, 8, f) != 8) break;
    std::uint64_t size = readBigEndian(hdr, 4);
    std::uint64_t headerSize = 8;
    if (size == 1) {  // 64-bit "largesize" follows the type
      if (std::fread(hdr + 8, 1, 8, f) != 8) break;
      size = readBigEndian(hdr + 8, 8);
      headerSize = 16;
    }
    const bool isMoov = std::memcmp(hdr + 4, "moov", 4) == 0;
    const bool isMdat = std::memcmp(hdr + 4, "mdat", 4) == 0;
    if (isMoov && moov < 0) moov = pos;
    if (isMdat && mdat < 0) mdat = pos;
    if (size == 0) break;  // box extends to the end of the file
    if (size < headerSize || size > static_cast<std::uint64_t>(INT64_MAX - pos)) break;
    pos += static_cast<long long>(size);
  }
  std::fclose(f);
  return moov >= 0 && (mdat < 0 || moov < mdat);
}

struct ProbeState {
  AVFormatContext* fmt = nullptr;
  AVCodecContext* dec = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* pkt = nullptr;
  SwsContext* sws = nullptr;
  ~ProbeState() {
    sws_freeContext(sws);
    av_packet_free(&pkt);
    av_frame_free(&frame);
    avcodec_free_context(&dec);
    avformat_close_input(&fmt);
  }
};

void toRgba(ProbeState& st, const AVFrame* f, Image* out, const std::string& path) {
  const auto srcFmt = static_cast<AVPixelFormat>(f->format);
  st.sws = sws_getCachedContext(
      st.sws, f->width, f->height, srcFmt, f->width, f->height, AV_PIX_FMT_RGBA,
      SWS_BICUBIC | SWS_ACCURATE_RND | SWS_FULL_CHR_H_INT, nullptr, nullptr, nullptr);
  if (st.sws == nullptr)
    throw InputError("cannot decode video '" + path + "': sws_getContext failed");
  // The frame's own matrix and range (BT.709 limited for our files); RGB out is full range.
  const int* yuv = sws_getCoefficients(f->colorspace);
  const int srcFull = f->color_range == AVCOL_RANGE_JPEG ? 1 : 0;
  sws_setColorspaceDetails(st.sws, yuv, srcFull, sws_getCoefficients(SWS_CS_DEFAULT), 1, 0, 1 << 16,
                           1 << 16);
  *out = Image(f->width, f->height);
  std::uint8_t* dst[1] = {out->rgba.data()};
  const int dstStride[1] = {f->width * 4};
  if (sws_scale(st.sws, f->data, f->linesize, 0, f->height, dst, dstStride) != f->height) {
    throw InputError("cannot decode video '" + path + "': sws_scale failed");
  }
}

}  // namespace

VideoInfo probeVideo(const std::string& path, int decodeFrameIndex, Image* decoded) {
  quietLibavLogs();
  auto bad = [&](const std::string& what, int rc) {
    return InputError("cannot read video '" + path + "': " + what + " failed: " + avErr(rc));
  };
  VideoInfo info;
  info.faststart = moovBeforeMdat(path);

  ProbeState st;
  const std::string url = fileUrl(path);
  int rc = avformat_open_input(&st.fmt, url.c_str(), nullptr, nullptr);
  if (rc < 0) throw bad("avformat_open_input", rc);
  rc = avformat_find_stream_info(st.fmt, nullptr);
  if (rc < 0) throw bad("avformat_find_stream_info", rc);
  const AVCodec* codec = nullptr;
  const int index = av_find_best_stream(st.fmt, AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0);
  if (index < 0) throw bad("av_find_best_stream(video)", index);
  if (codec == nullptr) throw bad("finding a decoder", AVERROR_DECODER_NOT_FOUND);
  const AVStream* stream = st.fmt->streams[index];
  const AVCodecParameters* par = stream->codecpar;

  info.codec = avcodec_get_name(par->codec_id);
  const char* pf = av_get_pix_fmt_name(static_cast<AVPixelFormat>(par->format));
  info.pixelFormat = pf != nullptr ? pf : "unknown";
  info.width = par->width;
  info.height = par->height;
  AVRational rate = stream->avg_frame_rate;
  if (rate.num == 0 || rate.den == 0) rate = stream->r_frame_rate;
  info.fps = (rate.num != 0 && rate.den != 0) ? av_q2d(rate) : 0.0;
  const char* cs = av_color_space_name(par->color_space);
  info.colorSpace = cs != nullptr ? cs : "unknown";
  const char* cr = av_color_range_name(par->color_range);
  info.colorRange = cr != nullptr ? cr : "unknown";

  st.dec = avcodec_alloc_context3(codec);
  st.frame = av_frame_alloc();
  st.pkt = av_packet_alloc();
  if (st.dec == nullptr || st.frame == nullptr || st.pkt == nullptr) {
    throw bad("allocation", AVERROR(ENOMEM));
  }
  rc = avcodec_parameters_to_context(st.dec, par);
  if (rc < 0) throw bad("avcodec_parameters_to_context", rc);
  rc = avcodec_open2(st.dec, codec, nullptr);
  if (rc < 0) throw bad("avcodec_open2", rc);

  auto drain = [&] {
    for (;;) {
      const int r = avcodec_receive_frame(st.dec, st.frame);
      if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return;
      if (r < 0) throw bad("avcodec_receive_frame", r);
      if (info.frames == decodeFrameIndex && decoded != nullptr)
        toRgba(st, st.frame, decoded, path);
      ++info.frames;
      av_frame_unref(st.frame);
    }
  };
  for (;;) {
    rc = av_read_frame(st.fmt, st.pkt);
    if (rc == AVERROR_EOF) break;
    if (rc < 0) throw bad("av_read_frame", rc);
    if (st.pkt->stream_index == index) {
      const int r = avcodec_send_packet(st.dec, st.pkt);
      av_packet_unref(st.pkt);
      if (r < 0) throw bad("avcodec_send_packet", r);
      drain();
    } else {
      av_packet_unref(st.pkt);
    }
  }
  rc = avcodec_send_packet(st.dec, nullptr);
  if (rc < 0) throw bad("avcodec_send_packet(flush)", rc);
  drain();

  if (decodeFrameIndex >= info.frames) {
    throw InputError("cannot read video '" + path + "': frame " + std::to_string(decodeFrameIndex) +
                     " requested, the file has " + std::to_string(info.frames));
  }
  return info;
}

}  // namespace partsim
