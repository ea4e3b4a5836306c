"""One torch thread: on a shared 2-core machine, thread contention costs more than it gains."""

import torch

torch.set_num_threads(1)
