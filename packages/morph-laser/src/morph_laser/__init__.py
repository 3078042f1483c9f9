"""morph-laser: LASeR (Song et al., ICLR 2025), a GA over voxel bodies whose offspring a
chat model proposes, behind any OpenAI-compatible chat endpoint.

``LaserSearch`` has morph-evolve's interface (``ask`` / ``select`` / ``commit``), so every
control schedule works with it; ``ChatClient`` speaks the chat-completions protocol with the
standard library alone; ``parse_grid`` reads a design out of free text.
"""

from morph_laser import prompts
from morph_laser.chat import API_KEY_ENV, ChatClient, ChatError
from morph_laser.parse import parse_grid
from morph_laser.prompts import user_prompt
from morph_laser.search import Chat, LaserConfig, LaserLog, LaserSearch

__version__ = "0.1.0"

__all__ = [
    "API_KEY_ENV",
    "Chat",
    "ChatClient",
    "ChatError",
    "LaserConfig",
    "LaserLog",
    "LaserSearch",
    "__version__",
    "parse_grid",
    "prompts",
    "user_prompt",
]
