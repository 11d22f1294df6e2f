// Test helper: a perception pipeline with its context and observation, run frame by frame.
#pragma once

#include <string>

#include "foresight/perception/pipeline.hpp"

namespace foresight::perception::test {

struct Perceiver {
  PerceptionPipeline pipeline;
  PerceptionContext context;
  Observation obs;

  explicit Perceiver(const PerceptionConfig& config = {})
      : pipeline(config), context(pipeline.AllocateContext()), obs(pipeline.AllocateObservation()) {}
  const Observation& Run(const RgbdInput& input, const TargetRequest& request = {}) {
    pipeline.Perceive(input, request, &context, &obs);
    return obs;
  }
  std::string message() const { return std::string(obs.message.view()); }
};

}  // namespace foresight::perception::test
