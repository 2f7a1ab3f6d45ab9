"""The browser environment: a FastAPI server streaming the virtual sanding station to a page.

The page (``static/``) draws the sander over the part with three.js - installed from the npm
registry into ``node_modules/`` by the set-up command, never copied here - and sends the
operator's mouse or gamepad; the server runs the session (:mod:`teleosand.experiments`):
the controller and the simulator step on the server at 60 Hz and the depth map streams back.
:mod:`.views` shapes what the page is sent of the session, :mod:`.messages` checks what it
sends.
"""

from ..extras import require

# Every module here needs the [virtual] extra (server.py imports fastapi at its top,
# messages.py pydantic; uvicorn runs the server, and its websocket protocol is websockets'):
# one check, before any of them, turns a missing one into a MissingExtraError.
for _module in ("fastapi", "uvicorn", "websockets", "pydantic"):
    require("virtual", _module)
del _module
