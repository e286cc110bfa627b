#pragma once
/// @file endpoint_base.hpp
/// @brief Internal: what writers (Publisher, Pusher) and readers (Subscriber, Puller) share.

#include <atomic>
#include <chrono>
#include <cstring>
#include <functional>
#include <memory>
#include <span>
#include <thread>
#include <type_traits>
#include <utility>

#include "icom/endpoint_monitor.hpp"
#include "icom/error.hpp"
#include "icom/frame.hpp"
#include "icom/internal/topic_transport.hpp"
#include "icom/internal/typed_slots.hpp"
#include "icom/loan.hpp"
#include "icom/message_traits.hpp"
#include "icom/sample.hpp"

namespace icom {
class Domain;
}

namespace icom::internal {

/// Holds the transport and offers what every endpoint has. Move-only, as the endpoint types
/// document: one owner per endpoint (a copy would share its transport, its slots and, for a
/// reader, compete with its handler thread for messages).
class EndpointBase {
 public:
  EndpointBase(const EndpointBase&) = delete;
  EndpointBase& operator=(const EndpointBase&) = delete;
  EndpointBase(EndpointBase&&) noexcept = default;
  EndpointBase& operator=(EndpointBase&&) noexcept = default;

  /// Wakes this endpoint's blocked calls; they, and later ones, return Errc::stopped.
  void close() noexcept {
    if (transport_) transport_->close();
  }
  bool closed() const noexcept { return !transport_ || transport_->closed(); }
  EndpointStatistics statistics() const noexcept {
    return transport_ ? transport_->statistics() : EndpointStatistics{};
  }
  /// A weak handle for reading this endpoint's statistics from another thread.
  EndpointMonitor monitor() const noexcept { return EndpointMonitor(transport_); }
  /// The topic's options as this endpoint uses them (transport resolved, pattern set).
  const TopicOptions& options() const noexcept { return transport_->options(); }
  const std::string& topic() const noexcept { return transport_->options().name; }
  explicit operator bool() const noexcept { return transport_ != nullptr; }

 protected:
  EndpointBase() noexcept = default;
  explicit EndpointBase(std::shared_ptr<TopicTransport> transport) noexcept : transport_(std::move(transport)) {}
  std::shared_ptr<TopicTransport> transport_;
};

/// Loans and publishes on lane 0 (Publisher, Pusher).
template <class T>
class WriterEndpoint : public EndpointBase {
  static_assert(Message<T>, "icom messages are icom::Frame or trivially copyable structs");
  static constexpr bool is_frame = std::is_same_v<T, Frame>;
  static constexpr bool is_variable = idl::Variable<T>;

 public:
  /// @brief Loans a slot to fill in place (waits up to block_timeout under Policy::block).
  /// A generated type with strings or sequences: see Loan<T> (in place on inproc; an object
  /// serialised at publish() elsewhere, where the wait for a slot then happens).
  Result<Loan<T>> loan() noexcept
    requires(!is_frame)
  {
    if constexpr (is_variable) {
      if (!transport_) return Result<Loan<T>>(Errc::closed);
      return TypedWrite<T>::loan(transport_, Lane::primary);
    } else {
      return wrap(loan_slot(sizeof(T)));
    }
  }
  /// @brief Loans a frame with room for `payload_bytes` (Errc::too_large above max_payload).
  Result<Loan<Frame>> loan(std::size_t payload_bytes) noexcept
    requires(is_frame)
  {
    if (payload_bytes > max_frame_payload()) return Result<Loan<Frame>>(Errc::too_large, topic());
    return wrap(loan_slot(sizeof(FrameHeader) + payload_bytes));
  }
  /// @brief Publishes a loan without copying it. The loan is consumed in every case.
  Result<void> publish(Loan<T>&& loan) noexcept {
    if constexpr (is_variable) {
      return TypedWrite<T>::publish(std::move(loan), Lane::primary);
    } else {
      auto handle = std::move(loan.handle_);
      return handle.publish();
    }
  }
  /// @brief Copies `value` and publishes it (DDS: serialised straight from `value`; a
  /// generated type with strings or sequences: serialised into the slot on shm and DDS,
  /// copy-constructed in it on inproc). Errc::too_large for a string or sequence above its
  /// bound or a message above max_payload.
  Result<void> publish(const T& value) noexcept
    requires(!is_frame)
  {
    if (!transport_) return Result<void>(Errc::closed);
    if constexpr (is_variable) {
      return TypedWrite<T>::publish_value(*transport_, Lane::primary, value);
    } else {
      return transport_->publish_copy(Lane::primary, nullptr, &value, sizeof(T));
    }
  }
  /// @brief A generated type with strings or sequences, moved into the slot on inproc (its
  /// strings and vectors are handed over, not copied); serialised elsewhere.
  Result<void> publish(T&& value) noexcept requires(is_variable) {
    if (!transport_) return Result<void>(Errc::closed);
    return TypedWrite<T>::publish_value(*transport_, Lane::primary, std::move(value));
  }
  /// @brief Copies a header and payload and publishes them (DDS: serialised straight from
  /// the caller's bytes); the header's payload_size is payload.size().
  Result<void> publish(const FrameHeader& header, std::span<const std::byte> payload) noexcept
    requires(is_frame)
  {
    if (!transport_) return Result<void>(Errc::closed);
    if (payload.size() > max_frame_payload()) return Result<void>(Errc::too_large, topic());
    return transport_->publish_copy(Lane::primary, &header, payload.data(), payload.size());
  }
  /// @brief The readers this writer reaches now: the subscribers (Publisher) or pullers
  /// (Pusher) attached to the topic (inproc, shm) or matched (DDS; a Pusher counts only the
  /// pullers it routes to, matched for `match_grace`).
  std::size_t readers() const noexcept { return transport_ ? transport_->readers() : 0; }
  /// @brief Waits until the writer reaches at least `count` readers (see readers()), for a
  /// writer whose first messages must reach them all: over DDS discovery takes a while, and a
  /// Pusher gives every message to a puller it has matched already. Errc::timeout when fewer
  /// are there after `timeout`, Errc::stopped once the endpoint is closed.
  Result<void> wait_for_readers(std::size_t count, std::chrono::milliseconds timeout) noexcept {
    if (!transport_) return Result<void>(Errc::closed);
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      if (transport_->closed()) return Result<void>(Errc::stopped, topic());
      if (transport_->readers() >= count) return {};
      if (std::chrono::steady_clock::now() >= deadline) return Result<void>(Errc::timeout, topic());
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }

 protected:
  using EndpointBase::EndpointBase;
  WriterEndpoint() noexcept = default;

 private:
  std::size_t max_frame_payload() const noexcept { return transport_ ? options().max_payload : 0; }
  Result<SlotView> loan_slot(std::size_t bytes) noexcept {
    if (!transport_) return Result<SlotView>(Errc::closed);
    return transport_->loan(Lane::primary, bytes);
  }
  Result<Loan<T>> wrap(Result<SlotView> slot) noexcept {
    if (!slot) return Result<Loan<T>>(slot.error());
    return Loan<T>(LoanHandle(transport_, *slot));
  }
};

/// The thread behind on_message() where the transport has none of its own (inproc, shm): it
/// receives and hands each message to the handler. Stopped (the transport closed, the thread
/// joined) with the endpoint that owns it.
class HandlerThread {
 public:
  HandlerThread(std::shared_ptr<TopicTransport> transport, std::function<void(const SlotView&)> deliver)
      : transport_(std::move(transport)), deliver_(std::move(deliver)), thread_([this] { run(); }) {}
  HandlerThread(const HandlerThread&) = delete;
  HandlerThread& operator=(const HandlerThread&) = delete;
  ~HandlerThread() {
    stop_.store(true, std::memory_order_release);
    transport_->close();  // wakes its receive()
    thread_.join();
  }

 private:
  void run() noexcept {
    while (!stop_.load(std::memory_order_acquire)) {
      // A bounded wait as well, so that a stop is seen even if a wake-up were missed.
      auto slot = transport_->receive(Lane::primary, 0,
                                      std::chrono::steady_clock::now() + std::chrono::milliseconds(200));
      if (!slot) {
        if (slot.error() == Errc::stopped || slot.error() == Errc::closed) return;
        continue;  // timeout; other errors are counted by the transport
      }
      try {
        deliver_(*slot);
      } catch (...) {
        // As documented: a handler that throws loses that message (the sample was released).
      }
    }
  }
  std::shared_ptr<TopicTransport> transport_;
  std::function<void(const SlotView&)> deliver_;
  std::atomic<bool> stop_{false};
  std::thread thread_;  // last: started once the members it uses exist
};

/// Receives on lane 0 (Subscriber, Puller).
template <class T>
class ReaderEndpoint : public EndpointBase {
  static_assert(Message<T>, "icom messages are icom::Frame or trivially copyable structs");

 public:
  /// @brief Waits up to `timeout` for the next message (Errc::timeout, Errc::stopped).
  Result<Sample<T>> receive(std::chrono::nanoseconds timeout) noexcept {
    return receive_until(deadline_after(timeout));
  }
  /// @brief Takes a message if one is there, without waiting (Errc::timeout if none).
  Result<Sample<T>> try_receive() noexcept { return receive_until(Clock::time_point::min()); }

  /// @brief Hands every message to `handler` instead of returning it from receive(), on
  /// every transport (docs/icom.md, "Handlers").
  ///
  /// DDS: as a DDS listener, in the thread that stores the message (one thread hand-off less
  /// per message): Cyclone's receive thread for a writer in another process, the writer's own
  /// thread, inside its publish(), for a writer in this process; an exception from the
  /// handler is caught, logged and the message counted in `dropped`. inproc and shm (no
  /// receive thread of their own): a thread of this endpoint's receives and calls the handler;
  /// an exception loses that message. On every transport: messages already received are handed
  /// over too; afterwards receive() and try_receive() return Errc::closed; the sample is valid
  /// during the call only (it is released when the handler returns); the handler is never run
  /// concurrently with itself. Cyclone's receive thread delivers every reader of the process:
  /// the handler should be short. Publishing from it on a `policy = block` DDS topic can stall
  /// that thread: the write may wait for acknowledgements (the writer keeps at most `depth`
  /// unacknowledged) that this very thread receives (bench_dds: 64 B round trips of 29 us
  /// median, 26 ms mean); use `keep_latest` topics for what a handler publishes. It may
  /// publish, but must not publish to a topic this endpoint reads in this process, close or
  /// destroy this endpoint, or call on_message() again. The handler thread of inproc and shm
  /// stops with this endpoint (when it is destroyed, or assigned to).
  /// @param handler called once per message, never concurrently with itself.
  /// @throws Error on an empty endpoint, or when a handler is set already.
  void on_message(std::function<void(const Sample<T>&)> handler) {
    if (!transport_) throw Error("on_message(): the endpoint is empty");
    if (handler_thread_)
      throw Error("topic '" + topic() + "': on_message() was called already (one handler per endpoint)");
    // The sample never outlives the call, and the transport outlives every call (it waits for
    // a call in progress before it goes): a non-owning pointer to it, no reference cycle.
    TopicTransport* transport = transport_.get();
    auto deliver = [transport, handler](const SlotView& slot) {
      const Sample<T> sample =
          make_sample(std::shared_ptr<TopicTransport>(std::shared_ptr<TopicTransport>(), transport), slot);
      if (sample) handler(sample);
    };
    if (transport_->set_handler(std::move(deliver))) return;
    // inproc, shm: a thread of our own. It holds the transport: samples share its ownership.
    handler_thread_ =
        std::make_unique<HandlerThread>(transport_, [transport = transport_, handler](const SlotView& slot) {
          const Sample<T> sample = make_sample(transport, slot);
          if (sample) handler(sample);
        });
  }

 protected:
  using EndpointBase::EndpointBase;
  ReaderEndpoint() noexcept = default;

 private:
  // A generated type's CDR that does not decode is refused (counted, logged) and the next
  // message taken, within the same deadline.
  static Sample<T> make_sample(std::shared_ptr<TopicTransport> transport, SlotView slot) noexcept {
    if constexpr (idl::Variable<T>) {
      return TypedRead<T>::sample(std::move(transport), slot);
    } else {
      return Sample<T>(SampleHandle(std::move(transport), slot));
    }
  }
  Result<Sample<T>> receive_until(Clock::time_point deadline) noexcept {
    if (!transport_ || handler_thread_) return Result<Sample<T>>(Errc::closed);
    for (;;) {
      auto slot = transport_->receive(Lane::primary, 0, deadline);
      if (!slot) return Result<Sample<T>>(slot.error());
      if (auto sample = make_sample(transport_, *slot)) return sample;
    }
  }
  std::unique_ptr<HandlerThread> handler_thread_;  // on_message() on inproc and shm
};

}  // namespace icom::internal
