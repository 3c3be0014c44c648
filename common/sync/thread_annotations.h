#pragma once
// Clang thread-safety annotations (https://clang.llvm.org/docs/ThreadSafetyAnalysis.html)
// behind macros that are no-ops on other compilers. Clang checks them with -Wthread-safety
// (CI's TSan build runs clang with -Werror=thread-safety); GCC builds ignore them.
//   class Queue {
//     void Push(int v) SPIRL_EXCLUDES(mu_);
//     Mutex mu_;
//     std::deque<int> items_ SPIRL_GUARDED_BY(mu_);
//   };

#if defined(__clang__)
#define SPIRL_THREAD_ANNOTATION(x) __attribute__((x))
#else
#define SPIRL_THREAD_ANNOTATION(x)
#endif

// A class that is a lock (a mutex type).
#define SPIRL_CAPABILITY(x) SPIRL_THREAD_ANNOTATION(capability(x))
// An RAII class that holds a lock for its lifetime.
#define SPIRL_SCOPED_CAPABILITY SPIRL_THREAD_ANNOTATION(scoped_lockable)
// A member that may be read or written only with the lock held.
#define SPIRL_GUARDED_BY(x) SPIRL_THREAD_ANNOTATION(guarded_by(x))
// A pointer member whose pointee may be accessed only with the lock held.
#define SPIRL_PT_GUARDED_BY(x) SPIRL_THREAD_ANNOTATION(pt_guarded_by(x))
// A function that the caller must call with the lock held.
#define SPIRL_REQUIRES(...) SPIRL_THREAD_ANNOTATION(requires_capability(__VA_ARGS__))
// A function that the caller must call without the lock (it takes the lock itself).
#define SPIRL_EXCLUDES(...) SPIRL_THREAD_ANNOTATION(locks_excluded(__VA_ARGS__))
// A function that takes / releases the lock.
#define SPIRL_ACQUIRE(...) SPIRL_THREAD_ANNOTATION(acquire_capability(__VA_ARGS__))
#define SPIRL_RELEASE(...) SPIRL_THREAD_ANNOTATION(release_capability(__VA_ARGS__))
// A function that returns a reference to the lock.
#define SPIRL_RETURN_CAPABILITY(x) SPIRL_THREAD_ANNOTATION(lock_returned(x))
// Turns the analysis off for one function (say why next to it).
#define SPIRL_NO_THREAD_SAFETY_ANALYSIS SPIRL_THREAD_ANNOTATION(no_thread_safety_analysis)
