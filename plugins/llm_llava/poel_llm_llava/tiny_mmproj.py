"""Write a tiny, valid LLaVA-style CLIP projector GGUF with the ``gguf`` package's writer.

It has the metadata keys and tensor names llama.cpp's clip loader
(tools/mtmd/clip.cpp, keys from clip-impl.h) reads for a LLaVA-1.5
projector (``clip.projector_type = mlp``): a one-block ViT over 14 x 14
patches of a 56 x 56 image (16 patches plus the class token), then the
two-layer MLP ``mm.0`` -> GELU -> ``mm.2`` whose output width must equal
the language model's embedding width (576 for SmolLM2-135M). The weights
are random: llama.cpp runs the real vision encoder and puts 16 real image
embeddings into the model, but they mean nothing, so only the code path
is tested, never image understanding.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: 56 x 56 pixels in 14 x 14 patches: 16 image tokens per image.
IMAGE_SIZE, PATCH_SIZE = 56, 14
IMAGE_TOKENS = (IMAGE_SIZE // PATCH_SIZE) ** 2


def write_tiny_mmproj(path: Path, out_width: int = 576, *, width: int = 32, heads: int = 2, ffn: int = 64,
                      hidden: int = 64, seed: int = 0, architecture: str = "clip") -> Path:
    """A projector GGUF at ``path`` whose image embeddings are ``out_width`` wide."""
    import gguf

    rng = np.random.default_rng(seed)
    writer = gguf.GGUFWriter(str(path), arch=architecture)
    writer.add_bool("clip.has_text_encoder", False)
    writer.add_bool("clip.has_vision_encoder", True)
    writer.add_bool("clip.has_llava_projector", True)
    writer.add_string("clip.projector_type", "mlp")
    writer.add_file_type(0)  # f32 (the patch convolution stays f16, as llama.cpp wants)
    writer.add_name("poel tiny clip (random weights, tests only)")
    for key, value in (("image_size", IMAGE_SIZE), ("patch_size", PATCH_SIZE), ("embedding_length", width),
                       ("feed_forward_length", ffn), ("projection_dim", out_width), ("block_count", 1),
                       ("attention.head_count", heads)):
        writer.add_uint32(f"clip.vision.{key}", value)
    writer.add_float32("clip.vision.attention.layer_norm_epsilon", 1e-5)
    writer.add_array("clip.vision.image_mean", [0.5, 0.5, 0.5])
    writer.add_array("clip.vision.image_std", [0.5, 0.5, 0.5])
    writer.add_bool("clip.use_gelu", True)

    def tensor(name: str, *shape: int, dtype=np.float32) -> None:  # numpy shape = ggml ne reversed
        writer.add_tensor(name, (rng.standard_normal(shape) * 0.1).astype(dtype))

    def norm(name: str) -> None:
        writer.add_tensor(f"{name}.weight", np.ones(width, np.float32))
        tensor(f"{name}.bias", width)

    tensor("v.patch_embd.weight", width, 3, PATCH_SIZE, PATCH_SIZE, dtype=np.float16)  # (out, in, kh, kw)
    tensor("v.class_embd", width)
    tensor("v.position_embd.weight", IMAGE_TOKENS + 1, width)
    norm("v.pre_ln")
    for part in ("attn_q", "attn_k", "attn_v", "attn_out"):
        tensor(f"v.blk.0.{part}.weight", width, width)
        tensor(f"v.blk.0.{part}.bias", width)
    norm("v.blk.0.ln1")
    norm("v.blk.0.ln2")
    tensor("v.blk.0.ffn_up.weight", ffn, width)
    tensor("v.blk.0.ffn_up.bias", ffn)
    tensor("v.blk.0.ffn_down.weight", width, ffn)
    tensor("v.blk.0.ffn_down.bias", width)
    tensor("mm.0.weight", hidden, width)
    tensor("mm.0.bias", hidden)
    tensor("mm.2.weight", out_width, hidden)  # (576, 64): image embeddings as wide as the model's
    tensor("mm.2.bias", out_width)
    writer.write_header_to_file()
    writer.write_kv_data_to_file()
    writer.write_tensors_to_file()
    writer.close()
    return path
