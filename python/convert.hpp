// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// What the module's functions share: numpy arrays to and from meshes and
// label vectors, JSON to Python objects, and running heavy work without the
// GIL while Ctrl-C stays live.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <variant>

#include "coseg/mesh.hpp"
#include "coseg/pipeline.hpp"

namespace coseg::python {

namespace py = pybind11;

/// One item of a `meshes` argument: a path (str or os.PathLike, read with
/// the GIL released) or a mesh built from a (V, F) pair.
using MeshItem = std::variant<std::string, Mesh>;

/// `obj` as a MeshItem; `where` ("meshes[2]") names it in messages.
/// \throw InvalidInput (ValueError) for anything else, or for V or F of the
///        wrong shape or type.
MeshItem meshItem(const py::handle& obj, const std::string& where);

/// A mesh from V (#V x 3, any real dtype) and F (#F x 3, an integer dtype).
Mesh meshFromArrays(const py::handle& V, const py::handle& F, const std::string& where);

/// (V, F) as numpy arrays: float64 #V x 3, int32 #F x 3.
py::tuple meshArrays(const Mesh& mesh);

/// A 1-D vector from `obj` (a numpy array or any sequence numpy converts):
/// of an integer dtype for intVector, a real one for realVector.
/// \throw InvalidInput naming `where`.
Eigen::VectorXi intVector(const py::handle& obj, const std::string& where);
Eigen::VectorXd realVector(const py::handle& obj, const std::string& where);

py::array_t<int32_t> toNumpy(const Eigen::VectorXi& v);
py::array_t<double> toNumpy(const Eigen::VectorXd& v);
py::array_t<double> toNumpy(const Eigen::MatrixXd& m);

/// A JSON value as the Python object json.loads gives.
py::object toPython(const nlohmann::json& j);

/// Runs `work` on a worker thread with the GIL released, checking for
/// signals every 0.1 s on the calling thread: when a Python signal handler
/// raises (Ctrl-C gives KeyboardInterrupt), the flag passed to `work` is
/// set, the worker is waited for (the library stops at its next step), and
/// the handler's exception is raised. Exceptions of `work` reach the caller.
void runInterruptibly(const std::function<void(const CancelFlag*)>& work);

}  // namespace coseg::python
