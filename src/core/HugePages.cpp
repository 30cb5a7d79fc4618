#include "marginal/core/HugePages.hpp"

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <string>

#if defined(__linux__)
#include <sys/auxv.h>
#include <sys/mman.h>
#include <unistd.h>
#endif

#include <SuiteSparse_config.h>

namespace marginal {

namespace {
bool hugePagesOff() {
    static const bool off = [] {
        const char* v = std::getenv("MARGINAL_HUGEPAGES");
        return v && std::string(v) == "0";
    }();
    return off;
}
}  // namespace

void adviseHugePages(void* p, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    constexpr std::uintptr_t kHuge = std::uintptr_t(1) << 21;
    if (!p || bytes < (std::size_t(4) << 20) || hugePagesOff()) return;
    const auto begin = reinterpret_cast<std::uintptr_t>(p);
    const std::uintptr_t a = (begin + kHuge - 1) & ~(kHuge - 1), e = (begin + bytes) & ~(kHuge - 1);
    if (e > a) (void)madvise(reinterpret_cast<void*>(a), e - a, MADV_HUGEPAGE);  // advice only: errors ignored
#else
    (void)p;
    (void)bytes;
#endif
}

namespace {
void* adviseMalloc(std::size_t n) {
    void* p = ::malloc(n);
    adviseHugePages(p, n);
    return p;
}
void* adviseCalloc(std::size_t n, std::size_t size) {
    void* p = ::calloc(n, size);
    if (size != 0 && n <= SIZE_MAX / size) adviseHugePages(p, n * size);
    return p;
}
void* adviseRealloc(void* q, std::size_t n) {
    void* p = ::realloc(q, n);
    adviseHugePages(p, n);
    return p;
}
}  // namespace

void useHugePagesInSuiteSparse() {
    static std::once_flag once;
    std::call_once(once, [] {
        // Only over SuiteSparse's own defaults (the C library's malloc family): a host
        // program that installed its own allocator keeps it. The advised functions allocate
        // and free with the same malloc, so blocks from before stay valid.
#if defined(SUITESPARSE_MAIN_VERSION) && SUITESPARSE_MAIN_VERSION >= 7
        if (SuiteSparse_config_malloc_func_get() != &::malloc || SuiteSparse_config_free_func_get() != &::free) return;
        SuiteSparse_config_malloc_func_set(adviseMalloc);
        SuiteSparse_config_calloc_func_set(adviseCalloc);
        SuiteSparse_config_realloc_func_set(adviseRealloc);
#else
        if (SuiteSparse_config.malloc_func != &::malloc || SuiteSparse_config.free_func != &::free) return;
        SuiteSparse_config.malloc_func = adviseMalloc;
        SuiteSparse_config.calloc_func = adviseCalloc;
        SuiteSparse_config.realloc_func = adviseRealloc;  // free_func stays ::free
#endif
    });
}

namespace {
// The hooks go in before main(), so that no thread can be inside SuiteSparse while they
// change (the calls at each use then only find them in place).
[[maybe_unused]] const bool kHooksInstalled = (useHugePagesInSuiteSparse(), true);
}  // namespace

void restartWithHugePages(char** argv) {
#if defined(__linux__) && defined(__GLIBC__)
    constexpr const char* kMarker = "MARGINAL_HUGEPAGES_RESTARTED";
    if (hugePagesOff() || std::getenv(kMarker)) return;  // off, or this is the restarted program
    if (getauxval(AT_SECURE)) return;  // setuid / capabilities: glibc drops the tunable, do not loop
    const char* t = std::getenv("GLIBC_TUNABLES");
    const std::string before = t ? t : "";
    if (before.find("glibc.malloc.hugetlb") != std::string::npos) return;  // the user chose already
    std::ifstream mode("/sys/kernel/mm/transparent_hugepage/enabled");
    std::string line;
    if (!std::getline(mode, line) || line.find("[madvise]") == std::string::npos) return;
    const std::string tunables = before + (before.empty() ? "" : ":") + "glibc.malloc.hugetlb=1";
    if (setenv(kMarker, "1", 1) != 0) return;
    if (setenv("GLIBC_TUNABLES", tunables.c_str(), 1) == 0) execv("/proc/self/exe", argv);
    // the restart failed: go on as we are, with the environment as it was
    if (t) setenv("GLIBC_TUNABLES", before.c_str(), 1);
    else unsetenv("GLIBC_TUNABLES");
    unsetenv(kMarker);
#else
    (void)argv;
#endif
}

}  // namespace marginal
