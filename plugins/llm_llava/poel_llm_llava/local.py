"""llama.cpp in process: a LLaVA-1.5 GGUF with its CLIP projector, or any text-only chat GGUF.

The answer is constrained by a GBNF grammar compiled from the JSON schema
(``LlamaGrammar.from_json_schema``), compiled once per set of object names.
With an ``mmproj`` file the ``Llava15ChatHandler`` formats the prompt and
embeds the image; without one the GGUF's own chat template is used and the
image is left out. The projector's header is checked against the model
before llama.cpp sees it (see :func:`check_projector`), so a wrong file is
a sentence naming the problem rather than "failed to load mtmd context".
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from poel_core.errors import MissingDependencyError, PoelError

from .chat import ChatReply, Message
from .gguf_info import NotGGUF, read_header

INSTALL_HINT = 'install it with: CMAKE_ARGS="-DGGML_NATIVE=OFF" pip install "llama-cpp-python[server]"'


def _llama_cpp():
    try:
        import llama_cpp
        from llama_cpp import llama_chat_format
    except ImportError as exc:
        raise MissingDependencyError(f"the llava plugin needs llama-cpp-python, which failed to import: {exc}",
                                     INSTALL_HINT) from None
    return llama_cpp, llama_chat_format


PROJECTOR_HINT = ("pass --set interpreter.mmproj=PATH with the projector made for this model (for LLaVA-v1.5-7B: "
                  "mmproj-model-f16.gguf from https://huggingface.co/mys/ggml_llava-v1.5-7b), "
                  "or drop interpreter.mmproj for a text-only model")


def check_projector(path: Path, model_width: int) -> None:
    """Raise a one-line PoelError unless ``path`` is a CLIP vision projector emitting ``model_width`` embeddings.

    A LLaVA projector ends in ``mm.2.weight`` with ggml shape (hidden, out):
    ``out`` is the width of the image embeddings put into the language
    model, which must equal the model's token-embedding width (4096 for
    LLaVA-1.5-7B, 576 for SmolLM2-135M). Projector types without an
    ``mm.2`` layer are left to llama.cpp's own check.
    """
    where = f"the CLIP projector {str(path)!r}"
    try:
        header = read_header(path)
    except NotGGUF as exc:
        raise PoelError(f"{where} cannot be used: {exc}", PROJECTOR_HINT) from None
    if header.architecture != "clip":
        raise PoelError(f"{where} is not a CLIP projector (its GGUF architecture is "
                        f"{header.architecture or 'not set'!r}, not 'clip')", PROJECTOR_HINT)
    if header.metadata.get("clip.has_vision_encoder") is False or "v.patch_embd.weight" not in header.tensors:
        raise PoelError(f"{where} has no vision tower (no v.patch_embd.weight)", PROJECTOR_HINT)
    final = header.tensors.get("mm.2.weight")
    if final is not None and len(final) == 2 and final[1] != model_width:
        raise PoelError(f"{where} makes {final[1]}-wide image embeddings but the model's embeddings are "
                        f"{model_width} wide: the projector belongs to another model", PROJECTOR_HINT)


def _quiet_mtmd() -> None:
    """Route libmtmd's logging through llama-cpp-python's logger (errors only unless verbose).

    Without this, every image prints libmtmd's debug lines ("add_text: ...",
    "encoding image slice...") to stderr, in the middle of a CLI's output.
    """
    try:
        from llama_cpp import _logger, mtmd_cpp

        mtmd_cpp.mtmd_log_set(_logger.llama_log_callback, None)
        mtmd_cpp.mtmd_helper_log_set(_logger.llama_log_callback, None)
    except (ImportError, AttributeError):  # an older llama-cpp-python without libmtmd: nothing to quiet
        pass


class LocalChat:
    """One loaded GGUF model; load once, ask many times."""

    kind = "local"

    def __init__(
        self,
        model_path: Path,
        mmproj_path: Path | None = None,
        *,
        n_ctx: int = 2048,
        n_threads: int = 2,
        n_gpu_layers: int = 0,
        seed: int = 0,
        max_tokens: int = 256,
        temperature: float = 0.0,
        chat_format: str | None = None,
    ) -> None:
        llama_cpp, chat_formats = _llama_cpp()
        self._llama_cpp = llama_cpp
        self.model_name = model_path.name
        self.takes_images = mmproj_path is not None
        self.max_tokens, self.temperature, self.seed = max_tokens, temperature, seed
        handler = None
        if mmproj_path is not None:
            try:
                handler = chat_formats.Llava15ChatHandler(clip_model_path=str(mmproj_path), verbose=False)
            except Exception as exc:  # llama.cpp reports a bad file as a bare ValueError/RuntimeError
                raise PoelError(f"could not load the CLIP projector {str(mmproj_path)!r}: {exc}",
                                PROJECTOR_HINT) from None
        try:
            self.llm = llama_cpp.Llama(
                model_path=str(model_path),
                chat_handler=handler,
                chat_format=None if handler else chat_format,
                n_ctx=n_ctx,
                n_threads=n_threads,
                n_gpu_layers=n_gpu_layers,
                seed=seed,
                verbose=False,
            )
        except Exception as exc:
            raise PoelError(f"llama.cpp could not load {str(model_path)!r}: {exc}",
                            "check that the file is a complete GGUF model (not a partial download)") from None
        if handler is not None:
            assert mmproj_path is not None
            try:
                check_projector(mmproj_path, self.llm.n_embd())
            except PoelError:
                self.close()
                raise
            self._init_projector(handler, mmproj_path)
        self._grammars: dict[str, Any] = {}

    def _init_projector(self, handler: Any, mmproj_path: Path) -> None:
        """llama-cpp-python loads the projector on the first image; load it now so a bad file fails here."""
        init = getattr(handler, "_init_mtmd_context", None)
        if init is None:
            return
        try:
            init(self.llm)
        except Exception as exc:
            self.close()
            raise PoelError(f"could not load the CLIP projector {str(mmproj_path)!r}: {exc}",
                            PROJECTOR_HINT) from None
        _quiet_mtmd()

    def chat(self, messages: Sequence[Message], schema: dict[str, Any], image_png: str | None) -> ChatReply:
        chat = [dict(m) for m in messages]
        if image_png is not None and self.takes_images:
            last = chat[-1]
            last["content"] = [  # type: ignore[assignment]
                {"type": "image_url", "image_url": {"url": f"data:image/png;base64,{image_png}"}},
                {"type": "text", "text": last["content"]},
            ]
        start = time.perf_counter()
        out = self.llm.create_chat_completion(
            messages=chat,
            grammar=self._grammar(schema),
            temperature=self.temperature,
            max_tokens=self.max_tokens,
            seed=self.seed,
        )
        seconds = time.perf_counter() - start
        choice = out["choices"][0]
        usage = out.get("usage") or {}
        return ChatReply(
            text=choice["message"].get("content") or "",
            model=self.model_name,
            finish_reason=choice.get("finish_reason"),
            seconds=seconds,
            prompt_tokens=usage.get("prompt_tokens"),
            completion_tokens=usage.get("completion_tokens"),
        )

    def _grammar(self, schema: dict[str, Any]):
        key = json.dumps(schema, sort_keys=True)
        if len(self._grammars) > 64:  # a long run with changing detections: keep the cache bounded
            self._grammars.clear()
        if key not in self._grammars:
            self._grammars[key] = self._llama_cpp.LlamaGrammar.from_json_schema(key, verbose=False)
        return self._grammars[key]

    def close(self) -> None:
        llm, self.llm = getattr(self, "llm", None), None
        if llm is not None:
            llm.close()
