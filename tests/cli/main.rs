//! The command line as a user meets it, and the SVG plots it writes. One
//! test binary for the group.

mod cli;
mod plot_svg;
