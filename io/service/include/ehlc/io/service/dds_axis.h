// The service over DDS (service.h): the controller node (io/nodes/controller_node.h) with its
// operator's requests (`ehlc axis`, --enable request) and a plant node in service mode
// (`ehlc plant-node --service`). Each segment is one run of the node's protocol, its ticks
// unbounded, its index the segment's. The setpoints are the setpoint topic's; before the first
// of a segment has come, the axis holds the position where it was enabled.
#pragma once

#include <ostream>
#include <string>

#include "ehlc/io/dds/transport.h"
#include "ehlc/io/nodes/controller_node.h"
#include "ehlc/io/service/service.h"

namespace ehlc::io::service {

class DdsServiceAxis final : public ServiceAxis {
 public:
  /// `controller` with NodeOptions::enable kRequest and the setpoint topic on.
  DdsServiceAxis(dds::Controller& controller, dds::RunInfo description, const StopFlag& stop) noexcept
      : controller_(controller), description_(std::move(description)), stop_(stop) {}

  bool await_enable(const std::function<void()>& beat, std::ostream& out) override;
  bool await_plant(const std::function<void()>& beat, std::ostream& out) override;
  CompensationResult run_segment(const Segment& segment, std::ostream& out) override;
  [[nodiscard]] std::string state_text() const override;
  [[nodiscard]] rt::AxisState state() const override { return controller_.session().state(); }
  LearningHand take_learning_hand() override;

 private:
  dds::Controller& controller_;
  dds::RunInfo description_;
  const StopFlag& stop_;
};

}  // namespace ehlc::io::service
