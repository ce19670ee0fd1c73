//! Text reports of the contract documents, shared by the subcommands.

use std::fmt::Write;

use crate::calib::{Formats, Frame, Vendor};

/// The matrix, with the convention stated.
pub fn frame_report(out: &mut String, frame: &Frame) {
    let _ = writeln!(out, "Frame M (P_robot = M · P_user; mm):");
    for row in frame.rows() {
        let _ = writeln!(
            out,
            "  [{:>12.6} {:>12.6} {:>12.6} {:>12.3} ]",
            row[0], row[1], row[2], row[3]
        );
    }
}

/// Every vendor format, one line each, with its units.
pub fn formats_report(out: &mut String, formats: &Formats) {
    let _ = writeln!(out, "Vendor formats:");
    for (vendor, label) in [
        (Vendor::Ur, "UR pose (m, rotation vector rad)"),
        (Vendor::Abb, "ABB wobjdata.uframe (mm, q1..q4 = w x y z)"),
        (Vendor::Kuka, "KUKA BASE_DATA (mm, A B C deg, Rz·Ry·Rx)"),
        (
            Vendor::Fanuc,
            "FANUC UFRAME (mm, W P R deg, Rz(R)·Ry(P)·Rx(W))",
        ),
        (Vendor::Ros, "ROS transform (m, x y z qx qy qz qw)"),
    ] {
        let _ = writeln!(out, "  {label}:\n    {}", formats.vendor_line(vendor));
    }
}
