// Transparent huge pages for the large, randomly accessed arrays of the linear algebra:
// the supernodal factor (CHOLMOD's allocations) and the Hessian being assembled.
//
// With 4 KiB pages a factor of tens of MB spans thousands of pages, more than the TLB
// holds, and the scatter of each supernode's update into its parent (and the assembly's
// writes into K_pp in a random node numbering) pays a page walk per access; inside a
// virtual machine each walk is nested and costs more. Linux's transparent huge pages
// (2 MiB) are off by default for a process unless it asks with madvise(MADV_HUGEPAGE)
// (Debian's default "madvise" mode). Measured on this project's 2-core machine
// (docs/bench-elasticity.md, eighth session): the N = 65536 factorization 13-15 % faster,
// the assembly ~1.5x. Where the kernel has no transparent huge pages the advice is
// ignored. Results are unchanged (only the page size of the memory differs).
#pragma once

#include <cstddef>

namespace marginal {

/// Advise the kernel to back [p, p + bytes) with huge pages (only blocks of at least
/// 4 MiB, and only their whole 2 MiB pages). Call before the memory is first written.
void adviseHugePages(void* p, std::size_t bytes);

/// Route SuiteSparse's (CHOLMOD's, UMFPACK's) allocations through malloc + the advice
/// above, unless a host program installed its own allocator there. Idempotent; done once
/// before main() (a static initializer of this library), and called again by each
/// SparseCholesky (a no-op then).
void useHugePagesInSuiteSparse();

/// For a command-line program, first thing in main(): restart the program (execv of
/// /proc/self/exe with the same arguments) with glibc's malloc told to ask for huge
/// pages for all its memory (GLIBC_TUNABLES=glibc.malloc.hugetlb=1, glibc >= 2.35), so
/// that the small hot arrays of a minimization (positions, forces, neighbour list: a few
/// MB together, in many arrays) get them too. Only on Linux with glibc, where the kernel's
/// transparent huge pages are in "madvise" mode, not for a privileged (AT_SECURE)
/// program, and not when GLIBC_TUNABLES already names the tunable. The restarted program
/// carries MARGINAL_HUGEPAGES_RESTARTED=1 and never restarts again. MARGINAL_HUGEPAGES=0
/// in the environment turns this and adviseHugePages off. Returns only if no restart took
/// place (a failed execv leaves the environment as it was). Measured
/// (docs/bench-fire.md, eighth session): FIRE at N = 16384 4-12 % faster; results
/// unchanged.
void restartWithHugePages(char** argv);

}  // namespace marginal
