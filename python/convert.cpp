// SPDX-License-Identifier: GPL-3.0-or-later
#include "convert.hpp"

#include <chrono>
#include <exception>
#include <thread>

#include "coseg/errors.hpp"

namespace coseg::python {

namespace {

std::string shapeText(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) s += (d ? ", " : "") + std::to_string(a.shape(d));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

/// `obj` as a numpy array, with no copy where it already is one.
py::array asArray(const py::handle& obj, const std::string& where) {
  try {
    return py::module_::import("numpy").attr("asarray")(obj);
  } catch (py::error_already_set&) {
    throw InvalidInput(where + ": not convertible to a numpy array");
  }
}

bool isInteger(const py::array& a) { return a.dtype().kind() == 'i' || a.dtype().kind() == 'u'; }
bool isReal(const py::array& a) { return isInteger(a) || a.dtype().kind() == 'f'; }

}  // namespace

Mesh meshFromArrays(const py::handle& Vobj, const py::handle& Fobj, const std::string& where) {
  const py::array V = asArray(Vobj, where + " V"), F = asArray(Fobj, where + " F");
  if (V.ndim() != 2 || V.shape(1) != 3 || !isReal(V))
    throw InvalidInput(where + ": V must be a #V x 3 array of real numbers, got shape " + shapeText(V) + " of dtype " +
                       std::string(py::str(V.dtype())));
  if (F.ndim() != 2 || F.shape(1) != 3 || !isInteger(F))
    throw InvalidInput(where + ": F must be a #F x 3 array of integers (triangles), got shape " + shapeText(F) +
                       " of dtype " + std::string(py::str(F.dtype())));
  const auto v = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(V);
  const auto f = py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(F);
  Eigen::MatrixXd vertices(v.shape(0), 3);
  Eigen::MatrixXi faces(f.shape(0), 3);
  const auto vv = v.unchecked<2>();
  const auto ff = f.unchecked<2>();
  for (py::ssize_t i = 0; i < v.shape(0); ++i)
    for (int c = 0; c < 3; ++c) vertices(i, c) = vv(i, c);
  for (py::ssize_t i = 0; i < f.shape(0); ++i)
    for (int c = 0; c < 3; ++c) {
      const long long index = ff(i, c);
      if (index < 0 || index >= v.shape(0))
        throw InvalidInput(where + ": face " + std::to_string(i) + " refers to vertex " + std::to_string(index) +
                           ", but there are " + std::to_string(v.shape(0)) + " vertices");
      faces(i, c) = static_cast<int>(index);
    }
  // Arrays get what a file gets: unreferenced vertices out, the unit frame.
  Mesh mesh = makeMesh(vertices, faces, where);
  mesh.defects.largestFace = 3;
  cleanMesh(mesh);
  return mesh;
}

MeshItem meshItem(const py::handle& obj, const std::string& where) {
  if (py::isinstance<py::str>(obj) || py::hasattr(obj, "__fspath__"))
    return py::str(py::module_::import("os").attr("fspath")(obj)).cast<std::string>();
  if ((py::isinstance<py::tuple>(obj) || py::isinstance<py::list>(obj)) && py::len(obj) == 2) {
    const py::sequence pair = py::reinterpret_borrow<py::sequence>(obj);
    return meshFromArrays(pair[0], pair[1], where);
  }
  throw InvalidInput(where + ": expected a path or a (V, F) pair, got " +
                     std::string(py::str(obj.get_type().attr("__name__"))));
}

py::tuple meshArrays(const Mesh& mesh) {
  py::array_t<double> V({static_cast<py::ssize_t>(mesh.V.rows()), py::ssize_t{3}});
  py::array_t<int32_t> F({static_cast<py::ssize_t>(mesh.F.rows()), py::ssize_t{3}});
  auto v = V.mutable_unchecked<2>();
  auto f = F.mutable_unchecked<2>();
  const Eigen::MatrixXd P = filePositions(mesh);  // in the file's units
  for (Eigen::Index i = 0; i < P.rows(); ++i)
    for (int c = 0; c < 3; ++c) v(i, c) = P(i, c);
  for (Eigen::Index i = 0; i < mesh.F.rows(); ++i)
    for (int c = 0; c < 3; ++c) f(i, c) = mesh.F(i, c);
  return py::make_tuple(V, F);
}

Eigen::VectorXi intVector(const py::handle& obj, const std::string& where) {
  const py::array a = asArray(obj, where);
  if (a.ndim() != 1 || !isInteger(a))
    throw InvalidInput(where + ": expected a 1-D array of integers, got shape " + shapeText(a) + " of dtype " +
                       std::string(py::str(a.dtype())));
  const auto values = py::array_t<long long, py::array::forcecast>::ensure(a);  // owns what v reads
  const auto v = values.unchecked<1>();
  Eigen::VectorXi out(v.shape(0));
  for (py::ssize_t i = 0; i < v.shape(0); ++i) out[i] = static_cast<int>(v(i));
  return out;
}

Eigen::VectorXd realVector(const py::handle& obj, const std::string& where) {
  const py::array a = asArray(obj, where);
  if (a.ndim() != 1 || !isReal(a))
    throw InvalidInput(where + ": expected a 1-D array of real numbers, got shape " + shapeText(a) + " of dtype " +
                       std::string(py::str(a.dtype())));
  const auto values = py::array_t<double, py::array::forcecast>::ensure(a);  // owns what v reads
  const auto v = values.unchecked<1>();
  Eigen::VectorXd out(v.shape(0));
  for (py::ssize_t i = 0; i < v.shape(0); ++i) out[i] = v(i);
  return out;
}

py::array_t<int32_t> toNumpy(const Eigen::VectorXi& v) {
  py::array_t<int32_t> a(v.size());
  std::copy(v.data(), v.data() + v.size(), a.mutable_data());
  return a;
}

py::array_t<double> toNumpy(const Eigen::VectorXd& v) {
  py::array_t<double> a(v.size());
  std::copy(v.data(), v.data() + v.size(), a.mutable_data());
  return a;
}

py::array_t<double> toNumpy(const Eigen::MatrixXd& m) {
  py::array_t<double> a({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
  auto out = a.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) out(i, j) = m(i, j);
  return a;
}

py::object toPython(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

void runInterruptibly(const std::function<void(const CancelFlag*)>& work) {
  CancelFlag cancel{false};
  std::exception_ptr failure;
  std::atomic<bool> finished{false};
  std::thread worker([&] {
    try {
      work(&cancel);
    } catch (...) {
      failure = std::current_exception();
    }
    finished = true;
  });
  while (!finished) {
    {
      py::gil_scoped_release release;
      for (int i = 0; i < 100 && !finished; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    if (!finished && PyErr_CheckSignals() != 0) {
      cancel = true;
      {
        py::gil_scoped_release release;
        worker.join();
      }
      throw py::error_already_set();
    }
  }
  worker.join();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace coseg::python
