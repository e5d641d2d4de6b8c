// Collision row, the peer: Coal 3 through Pinocchio's geometry model, on the same URDF
// primitives, the same checked self pairs and the same scene primitives as ours. Usage:
//   coal_collision URDF INPUTS
// INPUTS (text, written by peers/collision/run):
//   NQ NCONFIGS ITERS REPS
//   NPAIRS, then NPAIRS lines "frameA frameB" (Pinocchio BODY frame ids of our checked pairs)
//   NENV, then NENV lines "type a b c tx ty tz r00 r01 r02 r10 r11 r12 r20 r21 r22"
//     (type 0 box with half extents a b c, 1 cylinder radius a length b, 2 capsule, 3 sphere)
//   NCONFIGS lines of NQ numbers (Pinocchio's q order), then NCONFIGS verdicts (0/1) of ours
// Every robot geometry is paired with every scene geometry; the self pairs are every geometry
// of link A with every geometry of link B. Two ways, each stopping at the first collision:
// pinocchio::computeCollisions over the pair list (FK, geometry placements, one Coal collide
// per pair), and the same through a broad phase (coal::DynamicAABBTreeCollisionManager,
// Pinocchio's BroadPhaseManager). Prints {"list_ns": [...], "broadphase_ns": [...],
// "list_disagree": n, "broadphase_disagree": n, "pairs": n}.
#include <pinocchio/parsers/urdf.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/geometry.hpp>
#include <pinocchio/collision/collision.hpp>
#include <pinocchio/collision/broadphase.hpp>
#include <coal/broadphase/broadphase_dynamic_AABB_tree.h>
#include <chrono>
#include <fstream>
#include <iostream>
#include <memory>
#include <vector>

using namespace pinocchio;

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: coal_collision URDF INPUTS" << std::endl;
    return 2;
  }
  Model model;
  pinocchio::urdf::buildModel(argv[1], model);
  Data data(model);
  GeometryModel geom;
  pinocchio::urdf::buildGeom(model, argv[1], COLLISION, geom);
  const size_t nrobot = geom.ngeoms;
  std::ifstream in(argv[2]);
  long nq, n, iters, reps, npairs, nenv;
  in >> nq >> n >> iters >> reps >> npairs;
  if (nq != model.nq) {
    std::cerr << "coal_collision: nq mismatch" << std::endl;
    return 3;
  }
  std::vector<std::pair<FrameIndex, FrameIndex>> pairs(npairs);
  for (auto& p : pairs) in >> p.first >> p.second;
  in >> nenv;
  for (long k = 0; k < nenv; ++k) {
    int type;
    double a, b, c, t[3], r[9];
    in >> type >> a >> b >> c;
    for (auto& x : t) in >> x;
    for (auto& x : r) in >> x;
    std::shared_ptr<coal::CollisionGeometry> g;
    if (type == 0) g = std::make_shared<coal::Box>(2 * a, 2 * b, 2 * c);
    else if (type == 1) g = std::make_shared<coal::Cylinder>(a, b);
    else if (type == 2) g = std::make_shared<coal::Capsule>(a, b);
    else g = std::make_shared<coal::Sphere>(a);
    Eigen::Matrix3d R;
    R << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
    SE3 M(R, Eigen::Vector3d(t[0], t[1], t[2]));
    geom.addGeometryObject(GeometryObject("scene_" + std::to_string(k), 0, 0, M, g));
  }
  for (auto& p : pairs)
    for (size_t i = 0; i < nrobot; ++i)
      for (size_t j = 0; j < nrobot; ++j)
        if (geom.geometryObjects[i].parentFrame == p.first && geom.geometryObjects[j].parentFrame == p.second)
          geom.addCollisionPair(CollisionPair(i, j));
  for (size_t i = 0; i < nrobot; ++i)
    for (size_t k = nrobot; k < geom.ngeoms; ++k) geom.addCollisionPair(CollisionPair(i, k));
  GeometryData gdata(geom);
  std::vector<Eigen::VectorXd> qs(n, Eigen::VectorXd(nq));
  for (auto& q : qs)
    for (long j = 0; j < nq; ++j) in >> q[j];
  std::vector<int> ours(n);
  for (auto& v : ours) in >> v;

  GeometryData gdata_bp(geom);
  BroadPhaseManagerTpl<coal::DynamicAABBTreeCollisionManager> manager(&model, &geom, &gdata_bp);
  auto list = [&](long i) { return computeCollisions(model, data, geom, gdata, qs[i % n], true); };
  auto broad = [&](long i) { return computeCollisions(model, data, manager, qs[i % n], true); };
  long list_dis = 0, bp_dis = 0;
  for (long i = 0; i < n; ++i) {
    list_dis += (list(i) != (ours[i] != 0));
    bp_dis += (broad(i) != (ours[i] != 0));
  }
  std::vector<double> a, b;
  long sink = 0;
  for (long r = 0; r < reps; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    for (long i = 0; i < iters; ++i) sink += list(i);
    auto t1 = std::chrono::steady_clock::now();
    for (long i = 0; i < iters; ++i) sink += broad(i);
    auto t2 = std::chrono::steady_clock::now();
    a.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / iters);
    b.push_back(std::chrono::duration<double, std::nano>(t2 - t1).count() / iters);
  }
  auto arr = [](const std::vector<double>& v) {
    std::string s = "[";
    for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
    return s + "]";
  };
  std::cout << "{\"list_ns\": " << arr(a) << ", \"broadphase_ns\": " << arr(b)
            << ", \"list_disagree\": " << list_dis << ", \"broadphase_disagree\": " << bp_dis
            << ", \"pairs\": " << geom.collisionPairs.size() << ", \"robot_geoms\": " << nrobot
            << ", \"scene_geoms\": " << nenv << ", \"sink\": " << (sink > 0) << "}" << std::endl;
}
