#pragma once

#include "http_server.h"
#include "label_studio_fetcher.h"
#include "label_studio_service.h"

namespace grasp::api {

// The Label Studio adapter's two parts: the HTTP image fetcher and the core service it serves.
// Built with the handlers' Context (handlers.h), since that is where HttpServer hands the
// services to the handlers.
class LabelStudioBackend {
 public:
  LabelStudioBackend(const ServerOptions& options, RecognitionService& recognition,
                     AffordanceService& affordances, AnnotationService& annotations,
                     TrainingService& training)
      : fetcher_(options.label_studio, options.max_body_bytes),
        service_(recognition, affordances, annotations, training, fetcher_, options.keep_images) {}
  LabelStudioBackend(const LabelStudioBackend&) = delete;
  LabelStudioBackend& operator=(const LabelStudioBackend&) = delete;

  LabelStudioService& service() { return service_; }

 private:
  HttpImageFetcher fetcher_;
  LabelStudioService service_;
};

}  // namespace grasp::api
