// FK row, the peer: Pinocchio C++ computing the same link poses as ours. Reads a text file:
//   line 1: NQ NCONFIGS NFRAMES ITERS REPS
//   line 2: the Pinocchio frame ids of our links (BODY frames, one per link)
//   then NCONFIGS lines of NQ numbers (Pinocchio's q order)
// and the URDF path as argv[1], the file as argv[2]. Per repetition, times ITERS calls of
// pinocchio::forwardKinematics + updateFramePlacement of those frames (the same link poses as
// ours), and of framesForwardKinematics (every frame: joints, bodies, fixed joints) for
// reference. Prints one JSON object: {"peer_ns": [...], "frames_fk_ns": [...], "nframes": ...}.
#include <pinocchio/parsers/urdf.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <chrono>
#include <fstream>
#include <iostream>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: pinocchio_fk URDF INPUTS" << std::endl;
    return 2;
  }
  pinocchio::Model model;
  pinocchio::urdf::buildModel(argv[1], model);
  pinocchio::Data data(model);
  std::ifstream in(argv[2]);
  long nq, n, nf, iters, reps;
  in >> nq >> n >> nf >> iters >> reps;
  if (nq != model.nq) {
    std::cerr << "pinocchio_fk: nq " << nq << " but the model has " << model.nq << std::endl;
    return 3;
  }
  std::vector<pinocchio::FrameIndex> frames(nf);
  for (auto& f : frames) in >> f;
  std::vector<Eigen::VectorXd> qs(n, Eigen::VectorXd(nq));
  for (auto& q : qs)
    for (long j = 0; j < nq; ++j) in >> q[j];
  auto ours = [&](long i) {
    pinocchio::forwardKinematics(model, data, qs[i % n]);
    for (auto f : frames) pinocchio::updateFramePlacement(model, data, f);
  };
  double sink = 0;
  for (long i = 0; i < iters; ++i) ours(i);
  std::vector<double> a, b;
  for (long r = 0; r < reps; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    for (long i = 0; i < iters; ++i) {
      ours(i);
      sink += data.oMf[frames.back()].translation()[0];
    }
    auto t1 = std::chrono::steady_clock::now();
    for (long i = 0; i < iters; ++i) {
      pinocchio::framesForwardKinematics(model, data, qs[i % n]);
      sink += data.oMf[frames.back()].translation()[0];
    }
    auto t2 = std::chrono::steady_clock::now();
    a.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / iters);
    b.push_back(std::chrono::duration<double, std::nano>(t2 - t1).count() / iters);
  }
  std::cout << "{\"peer_ns\": [";
  for (size_t i = 0; i < a.size(); ++i) std::cout << (i ? ", " : "") << a[i];
  std::cout << "], \"frames_fk_ns\": [";
  for (size_t i = 0; i < b.size(); ++i) std::cout << (i ? ", " : "") << b[i];
  std::cout << "], \"nframes\": " << model.nframes << ", \"sink\": " << (sink != 0) << "}" << std::endl;
}
