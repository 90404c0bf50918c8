#pragma once

#include <memory>

#include "annotation.h"
#include "store_connection.h"

namespace grasp {

// Annotations in the affordance database's file, so a label and its count change together.
class SqlAnnotationRepository : public AnnotationRepository {
 public:
  explicit SqlAnnotationRepository(std::shared_ptr<StoreConnection> connection)
      : connection_(std::move(connection)) {}

  Annotation add(const Annotation& annotation) override;
  std::optional<Annotation> get(std::int64_t id) const override;
  std::vector<Annotation> list(const AnnotationFilter& filter) const override;
  std::size_t count(const AnnotationFilter& filter) const override;
  bool remove(std::int64_t id) override;
  std::vector<Annotation> replace_sources(const std::vector<Annotation>& annotations,
                                          const std::vector<std::string>& removed = {}) override;
  std::size_t remove_source(const std::string& source) override;
  ObjectAffordance rebuild_counts(const std::string& object, const AnnotationFilter& filter,
                                  const Precondition& precondition) override;

 private:
  std::shared_ptr<StoreConnection> connection_;
};

}  // namespace grasp
