#include <c10/util/Exception.h>

#include "core/log.hpp"

namespace motionlab {
namespace {

class SpdlogWarningHandler : public c10::WarningHandler {
 public:
  void process(const c10::SourceLocation& loc, const std::string& msg, const bool /*verbatim*/) override {
    spdlog::warn("libtorch: {} ({}:{})", msg, loc.file, loc.line);
  }
};

}  // namespace

void forward_torch_warnings() {
  static SpdlogWarningHandler handler;  // must outlive every warning
  c10::Warning::set_warning_handler(&handler);
}

}  // namespace motionlab
