# ui/: Dear ImGui panels, pure functions of (AppState&, Options&). Filled in by the viewer issue.
