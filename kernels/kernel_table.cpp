// The table of one ISA path's kernels (compiled once per path, as they are).
#include "kernels/isa_kernels.hpp"

namespace jamdem::JAMDEM_ISA_NS {

extern const KernelTable kKernels{compute_contact_forces, integrate, neighbours_in_range, near_rows_of_block};

}  // namespace jamdem::JAMDEM_ISA_NS
