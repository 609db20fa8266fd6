#include "train/teacher.h"

#include "engine/error.h"

namespace camdepth::train {

EncoderTeacher::EncoderTeacher(const Model& teacher) : net_(teacher) {
  net_.freeze_encoder();  // fails for a network without an encoder
  net_.train(false);      // batch norms (if any) keep the teacher's statistics
}

torch::Tensor EncoderTeacher::loss(const Graph& g, const torch::Tensor& rgb,
                                   const std::vector<Intrinsics>& k,
                                   const std::map<std::string, torch::Tensor>& student_skips) {
  std::map<std::string, torch::Tensor> teacher_skips;
  {
    torch::NoGradGuard no_grad;
    teacher_skips = net_.encoder_skips(g, rgb, k);
  }
  if (teacher_skips.empty() || teacher_skips.size() != student_skips.size())
    fail(ErrorKind::kInvalidArgument, "the teacher's encoder skips are not the student's");
  torch::Tensor total = torch::zeros({});
  for (const auto& [name, t] : teacher_skips) {
    const auto s = student_skips.find(name);
    if (s == student_skips.end() || !s->second.sizes().equals(t.sizes()))
      fail(ErrorKind::kInvalidArgument, "the student has no skip like the teacher's " + name);
    total = total + (s->second - t).pow(2).sum() / t.pow(2).sum().clamp_min(1e-12);
  }
  return total / double(teacher_skips.size());
}

}  // namespace camdepth::train
