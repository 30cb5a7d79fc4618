#include "marginal/core/HugePages.hpp"

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <string>

#if defined(__linux__)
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
    void* p = std::malloc(n);
    adviseHugePages(p, n);
    return p;
}
void* adviseCalloc(std::size_t n, std::size_t size) {
    void* p = std::calloc(n, size);
    if (size != 0 && n <= SIZE_MAX / size) adviseHugePages(p, n * size);
    return p;
}
void* adviseRealloc(void* q, std::size_t n) {
    void* p = std::realloc(q, n);
    adviseHugePages(p, n);
    return p;
}
}  // namespace

void useHugePagesInSuiteSparse() {
    static std::once_flag once;
    std::call_once(once, [] {
        SuiteSparse_config.malloc_func = adviseMalloc;
        SuiteSparse_config.calloc_func = adviseCalloc;
        SuiteSparse_config.realloc_func = adviseRealloc;
        SuiteSparse_config.free_func = std::free;
    });
}

void restartWithHugePages(char** argv) {
#if defined(__linux__) && defined(__GLIBC__)
    if (hugePagesOff()) return;
    const char* t = std::getenv("GLIBC_TUNABLES");
    std::string tunables = t ? t : "";
    if (tunables.find("glibc.malloc.hugetlb") != std::string::npos) return;  // set already: no loop
    std::ifstream mode("/sys/kernel/mm/transparent_hugepage/enabled");
    std::string line;
    if (!std::getline(mode, line) || line.find("[madvise]") == std::string::npos) return;
    tunables += (tunables.empty() ? "" : ":") + std::string("glibc.malloc.hugetlb=1");
    if (setenv("GLIBC_TUNABLES", tunables.c_str(), 1) != 0) return;
    execv("/proc/self/exe", argv);
    // the restart failed: go on as we are (without the tunable's effect)
#else
    (void)argv;
#endif
}

}  // namespace marginal
