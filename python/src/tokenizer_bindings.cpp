// trajcat.CatTokenizer: encode / decode / decode_at on numpy arrays, one chunk or a batch.
#include <ATen/ATen.h>
#include <ATen/DLConvertor.h>
#include <c10/core/InferenceMode.h>
#include <pybind11/stl.h>

#include "bindings.h"
#include "trajcat/codec/cat_tokenizer.h"
#include "trajcat/core/error.h"

namespace trajcat::python {
namespace {

using codec::CatTokenizer;

bool is_torch_tensor(const py::handle& value) {
  const py::handle type = py::type::of(value);
  return py::hasattr(type, "__module__") &&
         py::str(type.attr("__module__")).cast<std::string>() == "torch" &&
         py::str(type.attr("__name__")).cast<std::string>() == "Tensor";
}

/// A torch.Tensor as an at::Tensor sharing its memory through DLPack (no copy for a
/// contiguous float32 CPU tensor; another dtype is converted).
at::Tensor from_torch(const py::handle& value) {
  py::object dl = py::module_::import("torch.utils.dlpack")
                      .attr("to_dlpack")(value.attr("detach")().attr("contiguous")());
  auto* managed = static_cast<DLManagedTensor*>(PyCapsule_GetPointer(dl.ptr(), "dltensor"));
  TRAJCAT_CHECK(managed != nullptr, "torch tensor: DLPack export failed");
  PyCapsule_SetName(dl.ptr(), "used_dltensor");  // at::Tensor owns it now
  return at::fromDLPack(managed).to(at::kFloat);
}

/// A tensor as a torch.Tensor sharing its memory through DLPack.
py::object to_torch(const at::Tensor& t) {
  DLManagedTensor* managed = at::toDLPack(t.contiguous());
  py::capsule capsule(managed, "dltensor", [](PyObject* c) {
    if (PyCapsule_IsValid(c, "dltensor")) {  // never consumed by torch
      auto* m = static_cast<DLManagedTensor*>(PyCapsule_GetPointer(c, "dltensor"));
      m->deleter(m);
    }
  });
  return py::module_::import("torch.utils.dlpack").attr("from_dlpack")(capsule);
}

/// A float32 C-contiguous array of rank 2 or 3 (numpy, or a torch.Tensor without a copy) as a
/// tensor. NaN/Inf are refused, naming `what`.
at::Tensor tensor_view(const py::handle& value, const std::string& what) {
  if (is_torch_tensor(value)) {
    at::Tensor t = from_torch(value);
    TRAJCAT_CHECK(t.dim() == 2 || t.dim() == 3, "{}: expected 2 or 3 dimensions, got {}", what,
                  t.dim());
    TRAJCAT_CHECK(t.isfinite().all().item<bool>(), "{}: holds NaN or Inf", what);
    return t;
  }
  auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(value);
  TRAJCAT_CHECK(a, "{}: expected a numeric array", what);
  TRAJCAT_CHECK(a.ndim() == 2 || a.ndim() == 3, "{}: expected 2 or 3 dimensions, got {}", what,
                a.ndim());
  std::vector<int64_t> shape(a.shape(), a.shape() + a.ndim());
  at::Tensor t = at::from_blob(const_cast<float*>(a.data()), shape, at::kFloat);
  TRAJCAT_CHECK(t.isfinite().all().item<bool>(), "{}: holds NaN or Inf", what);
  return t.clone();  // the array may be a temporary conversion
}

/// A tensor as a numpy array that owns it (no copy).
py::array_t<float> tensor_to_numpy(const at::Tensor& t) {
  auto* owned = new at::Tensor(t.contiguous().to(at::kFloat));
  py::capsule free(owned, [](void* p) { delete static_cast<at::Tensor*>(p); });
  std::vector<py::ssize_t> shape(owned->sizes().begin(), owned->sizes().end());
  return py::array_t<float>(shape, owned->data_ptr<float>(), free);
}

/// The result in the kind of the input: a torch.Tensor for a torch.Tensor, else numpy.
py::object result(const at::Tensor& t, const py::handle& like) {
  if (is_torch_tensor(like)) return to_torch(t);
  return tensor_to_numpy(t);
}

py::object encode(const CatTokenizer& cat, const py::handle& actions, double fs) {
  const at::Tensor a = tensor_view(actions, "CatTokenizer.encode: actions");
  at::Tensor z;
  {
    py::gil_scoped_release release;
    c10::InferenceMode inference;
    z = a.dim() == 2 ? cat.encode_batch(a.unsqueeze(0), at::full({1}, fs, at::kFloat))[0]
                     : cat.encode_batch(a, at::full({a.size(0)}, fs, at::kFloat));
  }
  return result(z, actions);
}

py::object decode(const CatTokenizer& cat, const py::handle& latents, double fs, int64_t n) {
  const at::Tensor z = tensor_view(latents, "CatTokenizer.decode: latents");
  at::Tensor a;
  {
    py::gil_scoped_release release;
    c10::InferenceMode inference;
    a = z.dim() == 2 ? cat.decode_batch(z.unsqueeze(0), at::full({1}, fs, at::kFloat), n)[0]
                     : cat.decode_batch(z, at::full({z.size(0)}, fs, at::kFloat), n);
  }
  return result(a, latents);
}

py::array_t<float> decode_at(const CatTokenizer& cat, const py::handle& latents,
                             const py::handle& times, double fs) {
  const at::Tensor z = tensor_view(latents, "CatTokenizer.decode_at: latents");
  TRAJCAT_CHECK(z.dim() == 2, "CatTokenizer.decode_at: latents must be [K, D_z] (one chunk)");
  const std::vector<double> t = vector_of_double(times, "CatTokenizer.decode_at: times");
  data::Array2f out;
  {
    py::gil_scoped_release release;
    c10::InferenceMode inference;
    out = cat.decode_at(z, t, fs);
  }
  return to_numpy(out);  // numpy arrays are made with the GIL held
}

}  // namespace

void register_tokenizer(py::module_& m) {
  py::class_<CatTokenizer>(m, "CatTokenizer", "A trained CAT tokenizer (codec/cat_tokenizer.h).")
      .def_static(
          "load",
          [](const std::string& path) {
            py::gil_scoped_release release;
            return CatTokenizer::load(path);
          },
          py::arg("path"), "Loads and verifies a checkpoint of `trajcat train-tokenizer`")
      .def_property_readonly("num_latents", &CatTokenizer::num_latents, "K")
      .def_property_readonly("latent_dim", &CatTokenizer::latent_dim, "D_z")
      .def_property_readonly("action_dim", &CatTokenizer::action_dim, "D")
      .def("steps_for", &CatTokenizer::steps_for, py::arg("fs"),
           "N, the chunk length at fs Hz (round(fs · window_s))")
      .def("encode", &encode, py::arg("actions"), py::arg("fs"),
           "actions [N, D] or [B, N, D] in data units at fs Hz → latents [K, D_z] or [B, K, D_z]")
      .def("decode", &decode, py::arg("latents"), py::arg("fs"), py::arg("n"),
           "latents [K, D_z] or [B, K, D_z] → actions [n, D] or [B, n, D] at fs Hz")
      .def("decode_at", &decode_at, py::arg("latents"), py::arg("times"), py::arg("fs"),
           "latents [K, D_z] → actions at `times` seconds from the chunk start, conditioned on fs")
      .def(
          "set_refinement",
          [](CatTokenizer& cat, int64_t steps, double lr) {
            codec::LatentRefineOptions o;
            o.steps = steps;
            o.lr = lr;
            cat.set_refinement(o);
          },
          py::arg("steps"), py::arg("lr") = codec::LatentRefineOptions().lr,
          "Latent refinement at encode (codec/latent_refine.h): `steps` Adam steps of size `lr` "
          "on each chunk's latents against its own reconstruction, the best kept; 0 turns it off. "
          "Raises trajcat.Error on steps < 0 or lr ≤ 0")
      .def_property_readonly(
          "refinement",
          [](const CatTokenizer& cat) {
            py::dict d;
            d["steps"] = cat.refinement().steps;
            d["lr"] = cat.refinement().lr;
            return d;
          },
          "The encode refinement in use: {'steps': S, 'lr': L} (steps 0 = off)");
}

}  // namespace trajcat::python
