#pragma once

#include <httplib.h>

#include <string>

#include "annotation_service.h"

namespace grasp::api {

// POST /v1/annotations decoded from any of its three forms, as POST /v1/recognize takes them:
// multipart/form-data (an "image" file and fields), application/json ({"image": base64,
// "grasp", "object", "subject", "source"}), or the image itself (image/*,
// application/octet-stream) with the fields in the query. A field in the body beats the same
// field in the query. The answer's image points into the request or, for JSON, into `decoded`,
// which holds the base64-decoded bytes; both must outlive it.
//
// invalid_input for a missing image or grasp or a field of the wrong type; unsupported_media
// for other content types.
AnnotationRequest decode_annotation(const httplib::Request& request, std::string& decoded);

}  // namespace grasp::api
