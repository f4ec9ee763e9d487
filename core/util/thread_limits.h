// Bounds of a thread count (the pools of threads.h).
#pragma once

#include <string>

namespace plantnerf {

// The most threads a pool may have: 4 × std::thread::hardware_concurrency() (at least 8). More only
// adds memory and contention, and under a memory limit thread creation fails. DefaultThreadCount()
// (threads.h) is at most this; a ThreadPool asked for more throws UserError, as does one whose
// threads the system cannot start (the ones started are joined first: no hang, no terminate).
int MaxThreadCount();

// Checks a requested thread count (`option` names it, e.g. "--threads"): 0 (all cores) to
// MaxThreadCount(). Returns false with a message naming the option, the value and the range.
bool ThreadCountIsValid(int num_threads, const std::string& option, std::string* error);

}  // namespace plantnerf
