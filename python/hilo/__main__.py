"""``python -m hilo layout``: the message layouts and service settings as JSON (a Rust
test compares them with hilo-wire's)."""

import json
import sys

from . import constants, layout_of
from .messages import MESSAGES

if __name__ == "__main__":
    if sys.argv[1:] != ["layout"]:
        sys.exit("usage: python -m hilo layout")
    out = {
        "types": {c.type_name(): {"size": layout_of(c)[0], "align": layout_of(c)[1],
                                  "fields": [[f, o, s] for f, o, s in layout_of(c)[2]]} for c in MESSAGES},
        "settings": constants(),
    }
    print(json.dumps(out))
