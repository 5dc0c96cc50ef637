#include "render/video_probe.h"

#include <algorithm>
#include <cstring>
#include <limits>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libswscale/swscale.h>
}

#include "core/error.h"
#include "render/libav_support.h"

namespace facecap::render {
namespace {

// Everything libav hands out, freed on every way out.
struct Decoding {
  AVFormatContext* format = nullptr;
  AVCodecContext* video = nullptr;
  AVCodecContext* audio = nullptr;
  AVPacket* packet = av_packet_alloc();
  AVFrame* frame = av_frame_alloc();
  // RGB pictures in libav's own aligned, padded buffer: libswscale's SIMD paths write past the end
  // of a tight width × 3 row at widths that are not a multiple of 16 (heap corruption before).
  AVFrame* rgb = nullptr;
  SwsContext* sws = nullptr;
  ~Decoding() {
    av_frame_free(&rgb);
    avcodec_free_context(&video);
    avcodec_free_context(&audio);
    avformat_close_input(&format);
    av_packet_free(&packet);
    av_frame_free(&frame);
    sws_freeContext(sws);
  }
};

AVCodecContext* OpenDecoder(const AVStream* stream, const std::string& path) {
  const AVCodec* codec = avcodec_find_decoder(stream->codecpar->codec_id);
  if (codec == nullptr) throw FormatError(path, {}, "a stream FFmpeg can decode (no decoder for its codec)");
  AVCodecContext* context = avcodec_alloc_context3(codec);
  avcodec_parameters_to_context(context, stream->codecpar);
  context->pkt_timebase = stream->time_base;
  const int status = avcodec_open2(context, codec, nullptr);
  if (status < 0) {
    avcodec_free_context(&context);
    throw FormatError(path, {}, "a decodable stream: " + AvError(status));
  }
  return context;
}

}  // namespace

VideoInfo ProbeVideo(const std::filesystem::path& path, const std::function<void(std::int64_t, const RgbImage&)>& on_frame) {
  const std::string name = path.string();
  QuietLibav();
  Decoding d;
  int status = avformat_open_input(&d.format, name.c_str(), nullptr, nullptr);
  if (status < 0) throw IoError("cannot open the video " + name + ": " + AvError(status));
  status = avformat_find_stream_info(d.format, nullptr);
  if (status < 0) throw FormatError(name, {}, "a video FFmpeg can read: " + AvError(status));
  const int video_index = av_find_best_stream(d.format, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  if (video_index < 0) throw FormatError(name, {}, "a video stream");
  const int audio_index = av_find_best_stream(d.format, AVMEDIA_TYPE_AUDIO, -1, -1, nullptr, 0);
  const AVStream* video_stream = d.format->streams[video_index];
  d.video = OpenDecoder(video_stream, name);
  VideoInfo info;
  info.width = d.video->width;
  info.height = d.video->height;
  info.fps = av_q2d(video_stream->avg_frame_rate);
  info.video_codec = d.video->codec->name;
  if (audio_index >= 0) {
    d.audio = OpenDecoder(d.format->streams[audio_index], name);
    info.has_audio = true;
    info.audio_codec = d.audio->codec->name;
    info.audio_rate_hz = d.audio->sample_rate;
    info.audio_channels = d.audio->ch_layout.nb_channels;
  }

  std::int64_t audio_start = std::numeric_limits<std::int64_t>::max(), audio_end = std::numeric_limits<std::int64_t>::min();
  RgbImage picture;
  auto drain = [&](AVCodecContext* codec) {
    while ((status = avcodec_receive_frame(codec, d.frame)) >= 0) {
      if (codec == d.audio) {
        info.audio_samples += d.frame->nb_samples;
      } else {
        if (on_frame) {
          if (picture.width != d.frame->width || picture.height != d.frame->height) {
            picture = RgbImage(d.frame->width, d.frame->height);
            av_frame_free(&d.rgb);
            d.rgb = av_frame_alloc();
            d.rgb->format = AV_PIX_FMT_RGB24;
            d.rgb->width = d.frame->width;
            d.rgb->height = d.frame->height;
            if (av_frame_get_buffer(d.rgb, 64) < 0) throw Error(name + ": cannot allocate an RGB picture");
            sws_freeContext(d.sws);
            d.sws = sws_getContext(d.frame->width, d.frame->height, static_cast<AVPixelFormat>(d.frame->format),
                                   d.frame->width, d.frame->height, AV_PIX_FMT_RGB24, SWS_BICUBIC, nullptr, nullptr, nullptr);
            if (d.sws == nullptr) throw FormatError(name, {}, "pictures libswscale can convert to RGB");
          }
          sws_scale(d.sws, d.frame->data, d.frame->linesize, 0, d.frame->height, d.rgb->data, d.rgb->linesize);
          for (int y = 0; y < picture.height; ++y)
            std::memcpy(picture.Pixel(0, y), d.rgb->data[0] + static_cast<std::ptrdiff_t>(y) * d.rgb->linesize[0],
                        3 * static_cast<std::size_t>(picture.width));
          on_frame(info.frames, picture);
        }
        ++info.frames;
      }
      av_frame_unref(d.frame);
    }
    if (status != AVERROR(EAGAIN) && status != AVERROR_EOF) throw FormatError(name, {}, "decodable data: " + AvError(status));
  };
  while ((status = av_read_frame(d.format, d.packet)) >= 0) {
    if (d.packet->stream_index == audio_index && d.packet->pts != AV_NOPTS_VALUE) {
      audio_start = std::min(audio_start, d.packet->pts);
      audio_end = std::max(audio_end, d.packet->pts + d.packet->duration);
    }
    AVCodecContext* codec = d.packet->stream_index == video_index ? d.video
                            : d.packet->stream_index == audio_index ? d.audio
                                                                     : nullptr;
    if (codec != nullptr) {
      const int sent = avcodec_send_packet(codec, d.packet);
      if (sent < 0 && sent != AVERROR(EAGAIN)) throw FormatError(name, {}, "decodable packets: " + AvError(sent));
      drain(codec);
    }
    av_packet_unref(d.packet);
  }
  if (status != AVERROR_EOF) throw FormatError(name, {}, "a readable file: " + AvError(status));
  for (AVCodecContext* codec : {d.video, d.audio}) {
    if (codec == nullptr) continue;
    avcodec_send_packet(codec, nullptr);
    drain(codec);
  }
  info.video_duration_s = info.fps > 0 ? static_cast<double>(info.frames) / info.fps : 0.0;
  info.audio_decoded_s = info.audio_rate_hz > 0 ? static_cast<double>(info.audio_samples) / info.audio_rate_hz : 0.0;
  if (audio_index >= 0) {
    const AVStream* stream = d.format->streams[audio_index];
    if (stream->duration != AV_NOPTS_VALUE && stream->duration > 0)
      info.audio_duration_s = static_cast<double>(stream->duration) * av_q2d(stream->time_base);
    else if (audio_end > audio_start)  // priming lies before 0 on the timeline
      info.audio_duration_s = static_cast<double>(audio_end - std::max<std::int64_t>(audio_start, 0)) * av_q2d(stream->time_base);
  }
  return info;
}

}  // namespace facecap::render
