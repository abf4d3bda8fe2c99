# simulator: see DESIGN.md. Targets are added here as the stage lands.
