#include <array>
#include <string>

#include "engine/error.h"
#include "engine/ops/op.h"

namespace camdepth {

const OpDef& op_def(OpKind kind) {
  static const std::array<const OpDef*, 10> kOps{
      &kInputConvertOp, &kConvOp,  &kDeconvOp,    &kMaxPoolOp,  &kResizeOp,
      &kCamMapsOp,      &kHeadsOp, &kDepthwiseOp, &kUpsampleOp, &kDepthHeadsOp};
  for (const OpDef* op : kOps)
    if (op->kind == kind) return *op;
  fail(ErrorKind::kInvalidModel, "no op is registered for kind " + std::to_string(int(kind)));
}

bool has_weights(OpKind kind) { return op_def(kind).has_weights(); }

}  // namespace camdepth
