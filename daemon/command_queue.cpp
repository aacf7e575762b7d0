#include "daemon/command_queue.hpp"

#include <utility>

namespace rotahrs::daemon {

void CommandQueue::post(const DaemonCommand& command) {
  const std::lock_guard<std::mutex> lock(mutex_);
  commands_.push_back(command);
}

void CommandQueue::verdict(bool accepted, const std::string& reason) {
  const std::lock_guard<std::mutex> lock(mutex_);
  ++(accepted ? accepted_ : rejected_);
  if (!accepted) detail_ = "command rejected: " + reason;
}

std::vector<DaemonCommand> CommandQueue::take(DaemonStatus& st) {
  std::vector<DaemonCommand> todo;
  const std::lock_guard<std::mutex> lock(mutex_);
  todo.swap(commands_);
  st.counters.commands_accepted = accepted_;
  st.counters.commands_rejected = rejected_;
  if (!detail_.empty()) st.detail = std::exchange(detail_, {});  // the latest news stays
  return todo;
}

}  // namespace rotahrs::daemon
