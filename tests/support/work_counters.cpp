// The counters' one instance for the programs that count (CMS_CORE_WORK_COUNTERS: the timing test,
// the soak); the core copies compiled into them count here (cms/core/work_counters.hpp).
#include "cms/core/work_counters.hpp"

#ifndef CMS_CORE_WORK_COUNTERS
#error "work_counters.cpp belongs to a program whose core is compiled with CMS_CORE_WORK_COUNTERS"
#endif

namespace cms::core {
WorkCounters& work_counters() noexcept {
  static WorkCounters counters{};
  return counters;
}
}  // namespace cms::core
