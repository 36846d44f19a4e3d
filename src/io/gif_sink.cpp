#include "io/gif_sink.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavfilter/avfilter.h>
#include <libavfilter/buffersink.h>
#include <libavfilter/buffersrc.h>
#include <libavformat/avformat.h>
#include <libavutil/opt.h>
}

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "core/error.h"
#include "core/stopwatch.h"
#include "io/atomic_file.h"
#include "io/libav_util.h"

namespace partsim {

GifShape gifShape(int width, int height, int fps, const GifOptions& o) {
  GifShape s;
  s.width = std::min(width, std::max(16, o.width));
  s.height = std::max(1, static_cast<int>(std::lround(static_cast<double>(height) * s.width /
                                                      static_cast<double>(width))));
  s.step = std::max(1, (fps + o.maxFps - 1) / std::max(1, o.maxFps));
  return s;
}

struct GifSink::Impl {
  std::string path, tmp;
  int width = 0, height = 0, fps = 0;
  GifShape shape;
  long long pushed = 0, kept = 0;
  bool published = false;
  double seconds = 0.0;

  AVFilterGraph* graph = nullptr;
  AVFilterContext* source = nullptr;  // "buffer": the render's RGBA frames
  AVFilterContext* sink = nullptr;    // "buffersink": PAL8 frames with their palette
  AVCodecContext* enc = nullptr;
  AVFormatContext* fmt = nullptr;
  AVStream* stream = nullptr;
  AVFrame* in = nullptr;   // the frame handed to the graph
  AVFrame* out = nullptr;  // a frame from the graph
  AVPacket* pkt = nullptr;

  ~Impl() {
    av_frame_free(&in);
    av_frame_free(&out);
    av_packet_free(&pkt);
    avcodec_free_context(&enc);
    avfilter_graph_free(&graph);
    if (fmt != nullptr) {
      if (fmt->pb != nullptr) avio_closep(&fmt->pb);
      avformat_free_context(fmt);
    }
    if (!published && !tmp.empty()) removeQuietly(tmp);
  }

  void check(int rc, const char* call) const {
    if (rc < 0) throw RunError("GIF '" + path + "': " + call + " failed: " + avErr(rc));
  }

  // buffer -> fps is implicit (push() keeps every step-th frame) -> scale -> split ->
  // palettegen (one palette from all frames) + paletteuse (dithered) -> buffersink.
  void openGraph() {
    graph = avfilter_graph_alloc();
    if (graph == nullptr) check(AVERROR(ENOMEM), "avfilter_graph_alloc");
    graph->nb_threads = 1;  // the same bytes on every machine
    const std::string args = "video_size=" + std::to_string(width) + "x" + std::to_string(height) +
                             ":pix_fmt=" + std::to_string(AV_PIX_FMT_RGBA) +
                             ":time_base=" + std::to_string(shape.step) + "/" +
                             std::to_string(fps) + ":pixel_aspect=1/1";
    check(avfilter_graph_create_filter(&source, avfilter_get_by_name("buffer"), "in", args.c_str(),
                                       nullptr, graph),
          "avfilter_graph_create_filter(buffer)");
    check(avfilter_graph_create_filter(&sink, avfilter_get_by_name("buffersink"), "out", nullptr,
                                       nullptr, graph),
          "avfilter_graph_create_filter(buffersink)");
    const std::string chain = "scale=" + std::to_string(shape.width) + ":" +
                              std::to_string(shape.height) +
                              ":flags=lanczos,split[a][b];[a]palettegen=stats_mode=full[p];"
                              "[b][p]paletteuse=dither=sierra2_4a";
    AVFilterInOut* outputs = avfilter_inout_alloc();  // the graph's open input: our source
    AVFilterInOut* inputs = avfilter_inout_alloc();   // its open output: our sink
    if (outputs == nullptr || inputs == nullptr) {
      avfilter_inout_free(&outputs);
      avfilter_inout_free(&inputs);
      check(AVERROR(ENOMEM), "avfilter_inout_alloc");
    }
    outputs->name = av_strdup("in");
    outputs->filter_ctx = source;
    inputs->name = av_strdup("out");
    inputs->filter_ctx = sink;
    const int rc = avfilter_graph_parse_ptr(graph, chain.c_str(), &inputs, &outputs, nullptr);
    avfilter_inout_free(&outputs);
    avfilter_inout_free(&inputs);
    check(rc, "avfilter_graph_parse_ptr");
    check(avfilter_graph_config(graph, nullptr), "avfilter_graph_config");
  }

  void openEncoder() {
    const AVCodec* codec = avcodec_find_encoder(AV_CODEC_ID_GIF);
    if (codec == nullptr) throw RunError("GIF '" + path + "': no GIF encoder in this FFmpeg build");
    check(avformat_alloc_output_context2(&fmt, nullptr, "gif", nullptr),
          "avformat_alloc_output_context2(gif)");
    stream = avformat_new_stream(fmt, nullptr);
    enc = avcodec_alloc_context3(codec);
    if (stream == nullptr || enc == nullptr) check(AVERROR(ENOMEM), "avcodec_alloc_context3");
    enc->width = shape.width;
    enc->height = shape.height;
    enc->pix_fmt = AV_PIX_FMT_PAL8;
    enc->time_base = AVRational{shape.step, fps};
    enc->thread_count = 1;
    check(avcodec_open2(enc, codec, nullptr), "avcodec_open2(gif)");
    check(avcodec_parameters_from_context(stream->codecpar, enc),
          "avcodec_parameters_from_context");
    stream->time_base = enc->time_base;
    const int rc = avio_open(&fmt->pb, fileUrl(tmp).c_str(), AVIO_FLAG_WRITE);
    if (rc < 0) throw RunError("cannot write GIF '" + path + "': avio_open failed: " + avErr(rc));
    AVDictionary* opts = nullptr;
    av_dict_set(&opts, "loop", "0", 0);  // loop forever
    const int hr = avformat_write_header(fmt, &opts);
    av_dict_free(&opts);
    check(hr, "avformat_write_header");
  }

  void open() {
    quietLibavLogs();
    tmp = tempPathFor(path);
    openGraph();
    openEncoder();
    in = av_frame_alloc();
    out = av_frame_alloc();
    pkt = av_packet_alloc();
    if (in == nullptr || out == nullptr || pkt == nullptr) check(AVERROR(ENOMEM), "av_frame_alloc");
  }

  void encode(const AVFrame* f) {
    const char* call = "";
    check(encodeAndMux(enc, fmt, stream, pkt, f, &call), call);
  }

  // Encodes what the graph has ready (nothing until palettegen has seen the last frame).
  void drainGraph() {
    for (;;) {
      const int rc = av_buffersink_get_frame(sink, out);
      if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF) return;
      check(rc, "av_buffersink_get_frame");
      out->pict_type = AV_PICTURE_TYPE_NONE;
      encode(out);
      av_frame_unref(out);
    }
  }

  void add(const Image& image) {
    in->format = AV_PIX_FMT_RGBA;
    in->width = width;
    in->height = height;
    check(av_frame_get_buffer(in, 0), "av_frame_get_buffer");
    const auto row = static_cast<std::size_t>(width) * 4;
    for (int y = 0; y < height; ++y)
      std::memcpy(in->data[0] + static_cast<std::ptrdiff_t>(y) * in->linesize[0], image.pixel(0, y),
                  row);
    in->pts = kept++;
    check(av_buffersrc_add_frame(source, in), "av_buffersrc_add_frame");  // takes the buffer
    drainGraph();
  }
};

GifSink::GifSink(std::string path, int width, int height, int fps, GifOptions options)
    : impl_(std::make_unique<Impl>()) {
  if (width <= 0 || height <= 0 || fps <= 0)
    throw InputError("GIF '" + path + "': invalid size " + std::to_string(width) + "x" +
                     std::to_string(height) + " or fps " + std::to_string(fps));
  Impl& s = *impl_;
  s.path = std::move(path);
  s.width = width;
  s.height = height;
  s.fps = fps;
  s.shape = gifShape(width, height, fps, options);
  s.open();
}

GifSink::~GifSink() = default;

void GifSink::push(const Image& frame) {
  Impl& s = *impl_;
  if (frame.width != s.width || frame.height != s.height)
    throw RunError("GIF '" + s.path + "': frame is " + std::to_string(frame.width) + "x" +
                   std::to_string(frame.height) + ", expected " + std::to_string(s.width) + "x" +
                   std::to_string(s.height));
  Stopwatch sw;
  if (s.pushed++ % s.shape.step == 0) s.add(frame);
  s.seconds += sw.seconds();
}

void GifSink::finish() {
  Impl& s = *impl_;
  if (s.published) return;
  if (s.kept == 0) throw RunError("GIF '" + s.path + "': no frames were pushed");
  Stopwatch sw;
  s.check(av_buffersrc_add_frame(s.source, nullptr), "av_buffersrc_add_frame(end)");
  s.drainGraph();
  s.encode(nullptr);
  s.check(av_write_trailer(s.fmt), "av_write_trailer");
  s.check(avio_closep(&s.fmt->pb), "avio_closep");
  publishFile(s.tmp, s.path);
  s.published = true;
  s.seconds += sw.seconds();
}

const GifShape& GifSink::shape() const { return impl_->shape; }
double GifSink::fps() const { return static_cast<double>(impl_->fps) / impl_->shape.step; }
int GifSink::framesKept() const { return static_cast<int>(impl_->kept); }
double GifSink::seconds() const { return impl_->seconds; }

}  // namespace partsim
