#include "cpdip/runtime/protocol_plant.hpp"

#include <array>

#include "cpdip/runtime/realtime.hpp"

namespace cpdip::rt {

ProtocolPlant::ProtocolPlant(std::unique_ptr<DatagramLink> link) : link_(std::move(link)) {
  measurement_.healthy = false;  // nothing heard yet
  measurement_.in_counts = true;
}

Measurement ProtocolPlant::Read() noexcept {
  fresh_ = false;
  std::array<std::uint8_t, 256> buffer;
  // every queued datagram, up to a bound: a flood must not hold the loop
  // (what is left waits for the next period)
  for (int reads = 0; reads < kMaxReadsPerPeriod; ++reads) {
    const long n = link_->Receive(buffer);
    if (n == DatagramLink::kNone) break;
    protocol::MeasurementDatagram d;
    if (n < 0 || n > static_cast<long>(buffer.size()) ||
        protocol::Decode(std::span<const std::uint8_t>(buffer.data(), static_cast<std::size_t>(n)),
                         d) != protocol::DecodeError::kNone) {
      ++counts_.rejected;
      continue;
    }
    switch (window_.Accept(d.sequence)) {
      case protocol::SequenceWindow::Verdict::kNewest:
        ++counts_.received;
        last_ = d;
        fresh_ = true;
        break;
      case protocol::SequenceWindow::Verdict::kLate:
        ++counts_.received;
        ++counts_.late;
        break;
      default:
        ++counts_.rejected;
        break;
    }
  }
  if (fresh_) {
    const std::int64_t now = NowNs();
    measurement_.t_s = static_cast<double>(now - epoch_ns_) * 1e-9;
    // (a command the rig reports applied that this side sent within the
    // last 64; 0: none applied yet)
    const std::uint32_t applied = last_.command_sequence;
    if (applied != 0 && command_seq_ - applied < sent_ns_.size()) {
      age_.Add(now - sent_ns_[applied % sent_ns_.size()]);
    }
    for (int i = 0; i < 3; ++i) measurement_.positions[i] = last_.counts[i];
    measurement_.in_counts = true;
    measurement_.healthy = (last_.status & protocol::kStatusHealthy) != 0;
  }
  return measurement_;
}

void ProtocolPlant::Write(double u_v) noexcept {
  protocol::CommandDatagram c;
  c.sequence = ++command_seq_;
  c.flags = armed_ ? protocol::kFlagArm : 0u;
  const std::int64_t now = NowNs();
  sent_ns_[c.sequence % sent_ns_.size()] = now;
  c.runner_time_ns = static_cast<std::uint64_t>(now - epoch_ns_);
  c.command_v = static_cast<float>(u_v);
  std::array<std::uint8_t, protocol::kCommandSize> bytes;
  protocol::Encode(c, bytes);
  if (link_->Send(bytes)) {
    ++counts_.sent;
  } else {
    ++counts_.send_failed;
  }
}

PacketCounts ProtocolPlant::packets() const noexcept {
  PacketCounts c = counts_;
  const std::uint64_t unique = c.received;  // newest and late ones are each seen once
  c.lost_measurements = window_.span() > unique ? window_.span() - unique : 0;
  c.lost = c.lost_measurements + c.send_failed;
  c.framing_errors = link_->framing_errors();
  c.link_failures = link_->link_failures();
  return c;
}

}  // namespace cpdip::rt
