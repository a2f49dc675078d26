//! The command line as a user meets it, and the SVG plots it writes (as SVG
//! text, and rendered to pixels). One test binary for the group.

mod cli;
mod identify;
mod line;
mod plot_png;
mod plot_svg;
mod user_catalog;
