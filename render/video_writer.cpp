#include "render/video_writer.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <system_error>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/channel_layout.h>
#include <libavutil/opt.h>
#include <libswresample/swresample.h>
#include <libswscale/swscale.h>
}

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/options.h"
#include "render/libav_support.h"

namespace facecap::render {
namespace {

// The FFmpeg muxer for an output's extension, or nullptr.
const char* MuxerFor(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".mp4") return "mp4";
  if (ext == ".mov") return "mov";
  if (ext == ".mkv") return "matroska";
  return nullptr;
}

// Mono float samples from `rate` to `target_rate` (libswresample's default filter).
std::vector<float> Resample(const std::vector<float>& in, int rate, int target_rate) {
  SwrContext* swr = nullptr;
  AVChannelLayout mono = AV_CHANNEL_LAYOUT_MONO;
  int status = swr_alloc_set_opts2(&swr, &mono, AV_SAMPLE_FMT_FLT, target_rate, &mono, AV_SAMPLE_FMT_FLT, rate, 0, nullptr);
  if (status >= 0) status = swr_init(swr);
  if (status < 0) {
    swr_free(&swr);
    throw Error("cannot resample the audio from " + std::to_string(rate) + " Hz to " + std::to_string(target_rate) +
                " Hz for AAC: " + AvError(status));
  }
  std::vector<float> out(static_cast<std::size_t>(av_rescale(static_cast<std::int64_t>(in.size()), target_rate, rate) + 256));
  const auto* src = reinterpret_cast<const std::uint8_t*>(in.data());
  auto* dst = reinterpret_cast<std::uint8_t*>(out.data());
  int made = swr_convert(swr, &dst, static_cast<int>(out.size()), &src, static_cast<int>(in.size()));
  int total = std::max(made, 0);
  while (made > 0 && total < static_cast<int>(out.size())) {  // the filter's tail
    dst = reinterpret_cast<std::uint8_t*>(out.data() + total);
    made = swr_convert(swr, &dst, static_cast<int>(out.size()) - total, nullptr, 0);
    total += std::max(made, 0);
  }
  swr_free(&swr);
  out.resize(static_cast<std::size_t>(total));
  return out;
}

}  // namespace

void VideoOptions::Check() const {
  const char* owner = "VideoOptions";
  CheckOption(width >= 16 && width <= 8192 && width % 2 == 0, owner, "width", width, "must be even and 16..8192 pixels");
  CheckOption(height >= 16 && height <= 8192 && height % 2 == 0, owner, "height", height, "must be even and 16..8192 pixels");
  CheckOption(std::isfinite(fps) && fps >= 1.0 && fps <= 240.0, owner, "fps", fps, "must be 1..240");
  if (!audio.empty())
    CheckOption(audio_rate_hz >= 8000 && audio_rate_hz <= 192000, owner, "audio_rate_hz", audio_rate_hz, "must be 8000..192000 Hz");
  CheckOption(crf >= 0 && crf <= 51, owner, "crf", crf, "must be 0..51");
  CheckOption(audio_bit_rate >= 16000 && audio_bit_rate <= 512000, owner, "audio_bit_rate", audio_bit_rate,
              "must be 16000..512000 bits/s");
}

bool IsVideoPath(const std::filesystem::path& path) { return MuxerFor(path) != nullptr; }

struct VideoWriter::Impl {
  std::filesystem::path path, temporary;
  VideoOptions options;
  AVFormatContext* format = nullptr;
  AVCodecContext* video = nullptr;
  AVCodecContext* audio = nullptr;
  AVStream* video_stream = nullptr;
  AVStream* audio_stream = nullptr;
  SwsContext* sws = nullptr;
  AVFrame* picture = nullptr;
  AVFrame* rgb = nullptr;  // the caller's frame copied into an aligned, padded buffer
  AVFrame* sound = nullptr;
  AVPacket* packet = nullptr;
  std::vector<float> samples;  // mono at the encoder's rate
  int audio_rate = 0;
  std::int64_t frames = 0;
  std::int64_t samples_sent = 0;
  bool file_open = false;
  bool finished = false;

  ~Impl() {
    if (file_open) avio_closep(&format->pb);
    avcodec_free_context(&video);
    avcodec_free_context(&audio);
    avformat_free_context(format);
    sws_freeContext(sws);
    av_frame_free(&picture);
    av_frame_free(&rgb);
    av_frame_free(&sound);
    av_packet_free(&packet);
    if (!finished && !temporary.empty()) {
      std::error_code ignored;
      std::filesystem::remove(temporary, ignored);
    }
  }

  [[noreturn]] void Fail(const std::string& what, int code) const {
    throw IoError("writing the video " + path.string() + ": " + what + ": " + AvError(code));
  }

  // Sends `frame` (nullptr: flush) to `codec` and writes every packet that comes out.
  void Encode(AVCodecContext* codec, AVStream* stream, const AVFrame* frame) {
    int status = avcodec_send_frame(codec, frame);
    if (status < 0) Fail(std::string("encoding (") + codec->codec->name + ")", status);
    while (true) {
      status = avcodec_receive_packet(codec, packet);
      if (status == AVERROR(EAGAIN) || status == AVERROR_EOF) return;
      if (status < 0) Fail(std::string("encoding (") + codec->codec->name + ")", status);
      av_packet_rescale_ts(packet, codec->time_base, stream->time_base);
      packet->stream_index = stream->index;
      status = av_interleaved_write_frame(format, packet);
      if (status < 0) Fail("writing a packet", status);
    }
  }

  std::int64_t SamplesFor(std::int64_t frame_count) const {
    return std::llround(static_cast<double>(frame_count) / options.fps * audio_rate);
  }

  // Encodes audio up to sample `until` (exclusive): whole AAC frames, and with `last` the
  // shorter final one. Samples past the recording's end are silence.
  void EncodeAudio(std::int64_t until, bool last) {
    const int frame_size = audio->frame_size > 0 ? audio->frame_size : 1024;
    while (samples_sent < until) {
      const std::int64_t count = std::min<std::int64_t>(frame_size, until - samples_sent);
      if (count < frame_size && !last) return;
      int status = av_frame_make_writable(sound);
      if (status < 0) Fail("audio frame", status);
      sound->nb_samples = static_cast<int>(count);
      auto* out = reinterpret_cast<float*>(sound->data[0]);
      for (std::int64_t k = 0; k < count; ++k) {
        const std::int64_t i = samples_sent + k;
        out[k] = i < static_cast<std::int64_t>(samples.size()) ? samples[static_cast<std::size_t>(i)] : 0.0f;
      }
      sound->pts = samples_sent;
      Encode(audio, audio_stream, sound);
      samples_sent += count;
    }
  }
};

VideoWriter::VideoWriter(const std::filesystem::path& path, const VideoOptions& options) : impl_(std::make_unique<Impl>()) {
  options.Check();
  QuietLibav();
  const char* muxer = MuxerFor(path);
  if (muxer == nullptr)
    throw OptionsError("video output " + path.string() + ": the name must end in .mp4, .mov or .mkv (found \"" +
                       path.extension().string() + "\")");
  Impl& m = *impl_;
  m.path = path;
  m.options = options;
  io::RemoveStaleTemporaries(path);
  m.temporary = io::TemporaryPathFor(path);
  int status = avformat_alloc_output_context2(&m.format, nullptr, muxer, m.temporary.c_str());
  if (status < 0 || m.format == nullptr) m.Fail(std::string("no ") + muxer + " muxer", status);
  m.packet = av_packet_alloc();

  // Video: H.264 through libx264 where the FFmpeg build has it, else MPEG-4 part 2.
  const AVCodec* codec = avcodec_find_encoder_by_name("libx264");
  if (codec == nullptr) codec = avcodec_find_encoder(AV_CODEC_ID_H264);
  if (codec == nullptr) codec = avcodec_find_encoder(AV_CODEC_ID_MPEG4);
  if (codec == nullptr) throw Error("this FFmpeg build has neither an H.264 nor an MPEG-4 video encoder");
  m.video_stream = avformat_new_stream(m.format, nullptr);
  m.video = avcodec_alloc_context3(codec);
  // MPEG-4 part 2 takes time bases up to 65535; H.264 any.
  const AVRational rate = av_d2q(options.fps, codec->id == AV_CODEC_ID_MPEG4 ? 65535 : 1000000);
  m.video->width = options.width;
  m.video->height = options.height;
  m.video->pix_fmt = AV_PIX_FMT_YUV420P;
  m.video->framerate = rate;
  m.video->time_base = av_inv_q(rate);
  m.video->gop_size = std::max(1, static_cast<int>(std::lround(2.0 * options.fps)));
  // libswscale's RGB → YUV is BT.601, limited range; say so, so players convert back alike.
  m.video->colorspace = AVCOL_SPC_SMPTE170M;
  m.video->color_range = AVCOL_RANGE_MPEG;
  if (codec->id == AV_CODEC_ID_H264) {
    av_opt_set(m.video->priv_data, "preset", "medium", 0);
    av_opt_set(m.video->priv_data, "crf", std::to_string(options.crf).c_str(), 0);
  } else {
    m.video->flags |= AV_CODEC_FLAG_QSCALE;
    m.video->global_quality = FF_QP2LAMBDA * 3;
  }
  if (m.format->oformat->flags & AVFMT_GLOBALHEADER) m.video->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  status = avcodec_open2(m.video, codec, nullptr);
  if (status < 0) m.Fail(std::string("opening the ") + codec->name + " encoder", status);
  avcodec_parameters_from_context(m.video_stream->codecpar, m.video);
  m.video_stream->time_base = m.video->time_base;
  m.video_stream->avg_frame_rate = rate;
  m.picture = av_frame_alloc();
  m.picture->format = m.video->pix_fmt;
  m.picture->width = options.width;
  m.picture->height = options.height;
  status = av_frame_get_buffer(m.picture, 0);
  if (status < 0) m.Fail("allocating a picture", status);
  m.rgb = av_frame_alloc();
  m.rgb->format = AV_PIX_FMT_RGB24;
  m.rgb->width = options.width;
  m.rgb->height = options.height;
  status = av_frame_get_buffer(m.rgb, 64);
  if (status < 0) m.Fail("allocating an RGB picture", status);
  m.sws = sws_getContext(options.width, options.height, AV_PIX_FMT_RGB24, options.width, options.height,
                         AV_PIX_FMT_YUV420P, SWS_BICUBIC, nullptr, nullptr, nullptr);
  if (m.sws == nullptr) throw Error("libswscale cannot convert RGB24 to YUV 4:2:0 at this size");

  if (!options.audio.empty()) {
    const AVCodec* aac = avcodec_find_encoder(AV_CODEC_ID_AAC);
    if (aac == nullptr) throw Error("this FFmpeg build has no AAC encoder");
    const int input_rate = static_cast<int>(std::lround(options.audio_rate_hz));
    m.audio_rate = 48000;
    for (const int* r = aac->supported_samplerates; r != nullptr && *r != 0; ++r)
      if (*r == input_rate) m.audio_rate = input_rate;
    m.samples = m.audio_rate == input_rate ? options.audio : Resample(options.audio, input_rate, m.audio_rate);
    m.audio_stream = avformat_new_stream(m.format, nullptr);
    m.audio = avcodec_alloc_context3(aac);
    m.audio->sample_fmt = AV_SAMPLE_FMT_FLTP;  // mono: planar and packed are the same bytes
    m.audio->sample_rate = m.audio_rate;
    av_channel_layout_default(&m.audio->ch_layout, 1);
    m.audio->bit_rate = options.audio_bit_rate;
    m.audio->time_base = AVRational{1, m.audio_rate};
    if (m.format->oformat->flags & AVFMT_GLOBALHEADER) m.audio->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    status = avcodec_open2(m.audio, aac, nullptr);
    if (status < 0) m.Fail("opening the AAC encoder", status);
    avcodec_parameters_from_context(m.audio_stream->codecpar, m.audio);
    m.audio_stream->time_base = m.audio->time_base;
    m.sound = av_frame_alloc();
    m.sound->format = m.audio->sample_fmt;
    m.sound->sample_rate = m.audio_rate;
    av_channel_layout_copy(&m.sound->ch_layout, &m.audio->ch_layout);
    m.sound->nb_samples = m.audio->frame_size > 0 ? m.audio->frame_size : 1024;
    status = av_frame_get_buffer(m.sound, 0);
    if (status < 0) m.Fail("allocating an audio frame", status);
  }

  status = avio_open(&m.format->pb, m.temporary.c_str(), AVIO_FLAG_WRITE);
  if (status < 0) throw IoError("cannot write the video " + path.string() + " (" + m.temporary.string() + "): " + AvError(status));
  m.file_open = true;
  AVDictionary* muxer_options = nullptr;
  // The index at the front: players (and browsers) start without reading the whole file.
  if (std::strcmp(muxer, "matroska") != 0) av_dict_set(&muxer_options, "movflags", "+faststart", 0);
  status = avformat_write_header(m.format, &muxer_options);
  av_dict_free(&muxer_options);
  if (status < 0) m.Fail("writing the header", status);
}

VideoWriter::~VideoWriter() = default;

void VideoWriter::Write(const RgbImage& frame) {
  Impl& m = *impl_;
  FACECAP_CHECK(!m.finished);
  if (frame.width != m.options.width || frame.height != m.options.height)
    throw Error("video frame of " + std::to_string(frame.width) + "×" + std::to_string(frame.height) + " for a video of " +
                std::to_string(m.options.width) + "×" + std::to_string(m.options.height));
  int status = av_frame_make_writable(m.picture);
  if (status < 0) m.Fail("picture", status);
  // Through libav's aligned, padded RGB buffer: libswscale's SIMD paths read past the end of a
  // tight width × 3 row at widths that are not a multiple of 16.
  for (int y = 0; y < frame.height; ++y)
    std::memcpy(m.rgb->data[0] + static_cast<std::ptrdiff_t>(y) * m.rgb->linesize[0], frame.Pixel(0, y),
                3 * static_cast<std::size_t>(frame.width));
  sws_scale(m.sws, m.rgb->data, m.rgb->linesize, 0, frame.height, m.picture->data, m.picture->linesize);
  m.picture->pts = m.frames++;
  m.Encode(m.video, m.video_stream, m.picture);
  if (m.audio) m.EncodeAudio(m.SamplesFor(m.frames), false);
}

VideoSummary VideoWriter::Finish() {
  Impl& m = *impl_;
  FACECAP_CHECK(!m.finished);
  m.Encode(m.video, m.video_stream, nullptr);
  if (m.audio) {
    m.EncodeAudio(m.SamplesFor(m.frames), true);
    m.Encode(m.audio, m.audio_stream, nullptr);
  }
  int status = av_write_trailer(m.format);
  if (status < 0) m.Fail("writing the index", status);
  status = avio_closep(&m.format->pb);
  m.file_open = false;
  if (status < 0) m.Fail("closing the file", status);
  std::error_code error;
  std::filesystem::rename(m.temporary, m.path, error);
  if (error) throw IoError("cannot move the finished video " + m.temporary.string() + " to " + m.path.string() + ": " + error.message());
  m.finished = true;
  VideoSummary summary;
  summary.frames = m.frames;
  summary.duration_s = static_cast<double>(m.frames) / m.options.fps;
  summary.video_codec = m.video->codec->name;
  if (m.audio) {
    summary.audio_codec = m.audio->codec->name;
    summary.audio_duration_s = static_cast<double>(m.samples_sent) / m.audio_rate;
  }
  return summary;
}

}  // namespace facecap::render
