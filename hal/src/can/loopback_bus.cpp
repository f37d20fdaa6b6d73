// In-process CAN medium for unit tests (see loopback_bus.hpp).
#include "cms/hal/can/loopback_bus.hpp"

namespace cms::hal {

bool LoopbackPort::push(const CanFrame& f) noexcept {
  if (size_ == kQueue) {
    ++stats_.rx_dropped;  // like a socket whose receive buffer overflowed
    return false;
  }
  q_[(head_ + size_) % kQueue] = f;
  ++size_;
  return true;
}

IoResult LoopbackPort::send(const CanFrame& f) noexcept {
  if (refuse_sends_ > 0) {
    --refuse_sends_;
    ++stats_.tx_would_block;
    return IoResult::WouldBlock;
  }
  ++stats_.frames_sent;
  medium_->deliver(this, f);
  if (!is_error(f) && static_cast<std::int64_t>(f.id) == echo_id_) push(f);  // after the others got it
  return IoResult::Ok;
}

void LoopbackPort::inject_error(std::uint32_t error_bits) noexcept {
  CanFrame e;
  e.error = error_bits;
  push(e);
}

IoResult LoopbackPort::receive(CanFrame& f, std::int64_t deadline_ns) noexcept {
  ManualMonoClock& clock = medium_->clock();
  for (;;) {
    if (size_ == 0) medium_->service();
    if (size_ > 0) {
      f = q_[head_];
      head_ = (head_ + 1) % kQueue;
      --size_;
      if (is_error(f)) {
        ++stats_.error_frames;
        if ((f.error & kCanErrBusOff) != 0U) ++stats_.bus_off_events;
        if ((f.error & kCanErrController) != 0U) ++stats_.controller_problems;
        if ((f.error & kCanErrTxTimeout) != 0U) ++stats_.tx_timeouts;
      } else {
        ++stats_.frames_received;
      }
      return IoResult::Ok;
    }
    const std::int64_t now = clock.now_ns();
    if (now >= deadline_ns) return IoResult::WouldBlock;
    const std::int64_t step = medium_->step_ns_;
    clock.set(deadline_ns - now < step ? deadline_ns : now + step);
  }
}

LoopbackMedium::LoopbackMedium(ManualMonoClock& clock, std::int64_t step_ns) noexcept
    : clock_(clock), step_ns_(step_ns > 0 ? step_ns : 1) {
  for (auto& p : ports_) p.medium_ = this;
}

void LoopbackMedium::add_service(ServiceFn fn, void* ctx) noexcept {
  if (n_services_ == kMaxServices) return;
  fns_[n_services_] = fn;
  ctxs_[n_services_] = ctx;
  ++n_services_;
}

void LoopbackMedium::service() noexcept {
  if (in_service_) return;  // a peer waiting inside its own service must not re-enter
  in_service_ = true;
  for (std::size_t i = 0; i < n_services_; ++i) fns_[i](ctxs_[i], clock_.now_ns());
  in_service_ = false;
}

void LoopbackMedium::deliver(const LoopbackPort* from, const CanFrame& f) noexcept {
  std::size_t idx = 0;
  for (std::size_t i = 0; i < kMaxPorts; ++i) {
    if (&ports_[i] == from) idx = i;
  }
  trace_.push_back(Stamped{clock_.now_ns(), idx, f});
  for (auto& p : ports_) {
    if (&p != from) p.push(f);
  }
}

}  // namespace cms::hal
