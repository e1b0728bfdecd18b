// Experiment configs: YAML text -> the typed config (every key checked) -> run and group ids, and a
// key=value override (the part after the first newline of the input's first line, when there is one).
#include "config/experiment.hpp"
#include "core/config/node.hpp"
#include "core/config/schema.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace motionlab::config;
  std::string text(reinterpret_cast<const char*>(data), size);
  std::string override_text;
  if (!text.empty() && text[0] == '=') {  // "=key=value\n<yaml>": an override first
    const auto nl = text.find('\n');
    override_text = text.substr(1, nl == std::string::npos ? std::string::npos : nl - 1);
    text = nl == std::string::npos ? "" : text.substr(nl + 1);
  }
  motionlab::fuzz::expect_clean([&] {
    Node tree = parse_yaml(text, "fuzz.yaml");
    if (!override_text.empty()) apply_override(tree, override_text, "fuzz.yaml");
    ExperimentConfig config = bind<ExperimentConfig>(tree);
    (void)identify(config);
  });
  return 0;
}
