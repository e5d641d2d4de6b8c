// C++ Pinocchio FK timing peer for `cargo bench -p robots` (compiled by the bench when g++,
// libeigen3-dev and liburdfdom-headers-dev are installed; Pinocchio itself comes from PyPI `pin`).
// Usage: pinocchio_fk_bench URDF ITERATIONS -> {"ns_frames_fk": .., "ns_joint_fk": .., "nframes": ..}
#include <pinocchio/parsers/urdf.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <chrono>
#include <iostream>
int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: pinocchio_fk_bench URDF ITERATIONS" << std::endl;
    return 2;
  }
  pinocchio::Model model;
  pinocchio::urdf::buildModel(argv[1], model);
  pinocchio::Data data(model);
  const int n = 1000;
  std::vector<Eigen::VectorXd> qs;
  for (int i = 0; i < n; ++i) qs.push_back(pinocchio::randomConfiguration(model));
  long iters = std::atol(argv[2]);
  for (long i = 0; i < 10000; ++i) pinocchio::framesForwardKinematics(model, data, qs[i % n]);
  auto t0 = std::chrono::steady_clock::now();
  for (long i = 0; i < iters; ++i) pinocchio::framesForwardKinematics(model, data, qs[i % n]);
  auto t1 = std::chrono::steady_clock::now();
  for (long i = 0; i < iters; ++i) pinocchio::forwardKinematics(model, data, qs[i % n]);
  auto t2 = std::chrono::steady_clock::now();
  double a = std::chrono::duration<double, std::nano>(t1 - t0).count() / iters;
  double b = std::chrono::duration<double, std::nano>(t2 - t1).count() / iters;
  std::cout << "{\"ns_frames_fk\": " << a << ", \"ns_joint_fk\": " << b << ", \"nframes\": " << model.nframes << "}" << std::endl;
}
