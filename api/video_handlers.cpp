#include <memory>

#include "handlers.h"
#include "http_errors.h"
#include "http_util.h"
#include "json_codec.h"
#include "video_codec.h"
#include "video_request.h"

namespace grasp::api {
namespace {

// Thrown from a frame's callback when the client stopped reading: ends the recognition.
struct ClientGone {};

// The NDJSON body: the header line, a line per frame as it is recognized, the segments' line.
// The status (200) has left by the time a frame fails, so a failure is the last line instead,
// in the project's error shape: the one place a handler's path catches, because no exception
// handler can answer once the body has begun.
void stream_video(Context& context, const VideoRecognitionService::Turn& turn,
                  const DecodedVideo& decoded, const VideoInfo& info, httplib::DataSink& sink) {
  const auto line = [&sink](const Json& json) {
    const std::string text = dump(json) + "\n";
    if (!sink.write(text.data(), text.size())) throw ClientGone{};
  };
  try {
    line(encode_video_header(context.serving.require()->info(), info));
    const VideoRecognition result = context.video.recognize(
        turn, decoded.request,
        [&](const FrameRecognition& frame) { line(encode_video_frame(frame)); });
    line(encode_video_segments(result));
  } catch (const ClientGone&) {
    return;
  } catch (const Error& e) {
    const std::string text = error_body(e.code(), e.what()) + "\n";
    sink.write(text.data(), text.size());
  } catch (const std::exception& e) {
    const std::string text = error_body(ErrorCode::kInternal, e.what()) + "\n";
    sink.write(text.data(), text.size());
  }
  sink.done();
}

}  // namespace

void post_recognize_video(Context& context, const httplib::Request& request,
                          httplib::Response& response) {
  refuse_unknown_video_fields(request, false);
  std::shared_ptr<DecodedVideo> decoded = decode_video_request(request);
  // Every refusal that can be made before a network runs gets its own status.
  const VideoInfo info = context.video.check(decoded->request);
  decoded->request.abandoned = abandonment_check();
  if (wants_ndjson(request)) {
    // Taken before the 200 leaves, so that a video past the limit is refused with its status.
    auto turn = std::make_shared<VideoRecognitionService::Turn>(context.video.take_turn());
    response.status = 200;
    response.set_chunked_content_provider(
        "application/x-ndjson",
        [&context, turn, decoded, info](std::size_t, httplib::DataSink& sink) {
          stream_video(context, *turn, *decoded, info, sink);
          return true;
        });
    return;
  }
  Json frames = Json::array();
  const VideoRecognition result = context.video.recognize(
      decoded->request,
      [&frames](const FrameRecognition& frame) { frames.push_back(encode_video_frame(frame)); });
  send_json(response, 200, encode_video(result.model->info(), info, std::move(frames), result));
}

void post_annotation_video(Context& context, const httplib::Request& request,
                           httplib::Response& response) {
  refuse_unknown_video_fields(request, true);
  const std::unique_ptr<DecodedVideo> decoded = decode_video_request(request);
  SegmentLabel segment = decode_segment_label(request, *decoded);
  segment.video.abandoned = abandonment_check();
  Json items = Json::array();
  for (const Annotation& annotation : label_segment(context.video, context.annotations, segment)) {
    items.push_back(encode_annotation(annotation));
  }
  const std::size_t frames = items.size();
  send_json(response, 201, {{"frames", frames}, {"annotations", std::move(items)}});
}

}  // namespace grasp::api
