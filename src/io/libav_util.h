// libav_util.h — small helpers shared by the FFmpeg-library writers of src/io (video_sink,
// gif_sink); internal to src/io.
#pragma once

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/error.h>
#include <libavutil/log.h>
}

#include <mutex>
#include <string>

namespace partsim {

// Process-wide: keep x264's, the filters' and the muxers' info lines off stderr; errors show.
inline void quietLibavLogs() {
  static std::once_flag once;
  std::call_once(once, [] { av_log_set_level(AV_LOG_ERROR); });
}

// av_err2str is a C compound literal; this is the same text.
inline std::string avErr(int rc) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(rc, buf, sizeof buf);
  return buf;
}

// libav treats "name:" prefixes as protocols; "file:" keeps any path a plain file.
inline std::string fileUrl(const std::string& path) { return "file:" + path; }

// Sends `frame` to the encoder (nullptr: flush it) and writes every packet it returns to the
// muxer. Returns 0, or the failing call's (negative) code with `*call` naming it.
inline int encodeAndMux(AVCodecContext* enc, AVFormatContext* fmt, AVStream* stream, AVPacket* pkt,
                        const AVFrame* frame, const char** call) {
  *call = "avcodec_send_frame";
  if (const int rc = avcodec_send_frame(enc, frame); rc < 0) return rc;
  for (;;) {
    *call = "avcodec_receive_packet";
    const int rc = avcodec_receive_packet(enc, pkt);
    if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF) return 0;
    if (rc < 0) return rc;
    av_packet_rescale_ts(pkt, enc->time_base, stream->time_base);
    pkt->stream_index = stream->index;
    *call = "av_interleaved_write_frame";
    if (const int wr = av_interleaved_write_frame(fmt, pkt); wr < 0) return wr;
  }
}

}  // namespace partsim
