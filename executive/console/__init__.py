"""The operator console (`executive console`): a person at the controls.

The mission runs with a `world.person.Person` as its operator; a page in the
browser (served on the loopback address) shows the world, the tree, the
decisions and the person's learning curve, and relays their commands over
one WebSocket (`/ws`, docs/console.md). Modules: `protocol` (the messages
and their JSON Schema), `picture` (what a `state` message holds), `hub`
(the bridge between the server's thread and the mission's), `server` (the
Starlette app and uvicorn), `session` (running a mission at the console),
`scripted` (a scripted person that drives through the protocol only).
"""
