//! What the packaging checks read from a built ELF shared library (64-bit little-endian, the
//! only kind built here): its section names and the `GLIBC_x.y` versions it requires
//! (`.gnu.version_r`). A few dozen lines of header parsing instead of a dependency.

use anyhow::{bail, Context, Result};

/// What [`inspect`] found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ElfFacts {
    /// Every section name, in header order.
    pub sections: Vec<String>,
    /// Every version the library requires from `libc.so.6` and friends, e.g. `GLIBC_2.17`.
    pub required_versions: Vec<String>,
}

impl ElfFacts {
    /// The `.debug_*` sections (debug information).
    pub fn debug_sections(&self) -> Vec<&str> {
        self.sections
            .iter()
            .map(String::as_str)
            .filter(|s| s.starts_with(".debug") || s.starts_with(".zdebug"))
            .collect()
    }

    /// The highest `GLIBC_x.y[.z]` version required, as numbers (`None` if none is).
    pub fn max_glibc(&self) -> Option<Vec<u32>> {
        self.required_versions
            .iter()
            .filter_map(|v| parse_glibc(v))
            .max()
    }
}

/// `GLIBC_2.34` → `[2, 34]`; other version names (`GLIBC_PRIVATE`, `GCC_3.0`) → `None`.
pub fn parse_glibc(v: &str) -> Option<Vec<u32>> {
    v.strip_prefix("GLIBC_")?
        .split('.')
        .map(|p| p.parse().ok())
        .collect()
}

fn u16_at(b: &[u8], o: usize) -> Result<u16> {
    let s = b.get(o..o + 2).context("truncated ELF")?;
    Ok(u16::from_le_bytes([s[0], s[1]]))
}

fn u32_at(b: &[u8], o: usize) -> Result<u32> {
    let s = b.get(o..o + 4).context("truncated ELF")?;
    Ok(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
}

fn u64_at(b: &[u8], o: usize) -> Result<u64> {
    let s = b.get(o..o + 8).context("truncated ELF")?;
    let mut a = [0u8; 8];
    a.copy_from_slice(s);
    Ok(u64::from_le_bytes(a))
}

fn c_str(b: &[u8], o: usize) -> Result<String> {
    let rest = b.get(o..).context("string offset past the end")?;
    let end = rest
        .iter()
        .position(|&c| c == 0)
        .context("unterminated string")?;
    Ok(String::from_utf8_lossy(&rest[..end]).into_owned())
}

struct Section {
    name_off: u32,
    kind: u32,
    offset: usize,
    size: usize,
    link: u32,
}

/// Read the section names and required versions of the ELF64 LE image `b`.
pub fn inspect(b: &[u8]) -> Result<ElfFacts> {
    if b.get(..4) != Some(b"\x7fELF") {
        bail!("not an ELF file");
    }
    if b.get(4) != Some(&2) || b.get(5) != Some(&1) {
        bail!("not a 64-bit little-endian ELF file");
    }
    let shoff = u64_at(b, 0x28)? as usize;
    let shentsize = u16_at(b, 0x3A)? as usize;
    let shnum = u16_at(b, 0x3C)? as usize;
    let shstrndx = u16_at(b, 0x3E)? as usize;
    let mut sections = Vec::with_capacity(shnum);
    for i in 0..shnum {
        let h = shoff + i * shentsize;
        sections.push(Section {
            name_off: u32_at(b, h)?,
            kind: u32_at(b, h + 4)?,
            offset: u64_at(b, h + 0x18)? as usize,
            size: u64_at(b, h + 0x20)? as usize,
            link: u32_at(b, h + 0x28)?,
        });
    }
    let names_at = sections
        .get(shstrndx)
        .context("no section-name table")?
        .offset;
    let names = sections
        .iter()
        .map(|s| c_str(b, names_at + s.name_off as usize))
        .collect::<Result<Vec<_>>>()?;
    // SHT_GNU_verneed = 0x6ffffffe: Verneed entries, each with its Vernaux list.
    let mut required = Vec::new();
    for s in sections.iter().filter(|s| s.kind == 0x6fff_fffe) {
        let strings = sections
            .get(s.link as usize)
            .context("verneed without string table")?
            .offset;
        let mut at = s.offset;
        while at < s.offset + s.size {
            let count = u16_at(b, at + 2)? as usize;
            let mut aux = at + u32_at(b, at + 8)? as usize;
            for _ in 0..count {
                required.push(c_str(b, strings + u32_at(b, aux + 8)? as usize)?);
                let next = u32_at(b, aux + 12)? as usize;
                if next == 0 {
                    break;
                }
                aux += next;
            }
            let next = u32_at(b, at + 12)? as usize;
            if next == 0 {
                break;
            }
            at += next;
        }
    }
    required.sort();
    required.dedup();
    Ok(ElfFacts {
        sections: names,
        required_versions: required,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glibc_versions_order_numerically() {
        assert_eq!(parse_glibc("GLIBC_2.17"), Some(vec![2, 17]));
        assert_eq!(parse_glibc("GLIBC_2.2.5"), Some(vec![2, 2, 5]));
        assert_eq!(parse_glibc("GLIBC_PRIVATE"), None);
        assert_eq!(parse_glibc("GCC_3.0"), None);
        let f = ElfFacts {
            sections: vec![".text".into(), ".debug_info".into()],
            required_versions: vec![
                "GLIBC_2.2.5".into(),
                "GLIBC_2.34".into(),
                "GLIBC_2.4".into(),
            ],
        };
        assert_eq!(f.max_glibc(), Some(vec![2, 34]));
        assert_eq!(f.debug_sections(), [".debug_info"]);
    }

    #[test]
    fn reads_this_machines_libc() {
        // An independent ELF: the C library of the machine (absent on non-glibc systems).
        let Some(bytes) = ["/lib/x86_64-linux-gnu/libc.so.6", "/lib64/libc.so.6"]
            .iter()
            .find_map(|p| std::fs::read(p).ok())
        else {
            return;
        };
        let f = inspect(&bytes).unwrap();
        assert!(f.sections.iter().any(|s| s == ".text"), "{:?}", f.sections);
        assert!(f.sections.iter().any(|s| s == ".gnu.version_r"));
        // libc itself needs the dynamic loader's versions.
        assert!(
            f.required_versions.iter().any(|v| v.starts_with("GLIBC_")),
            "{:?}",
            f.required_versions
        );
    }

    #[test]
    fn rejects_what_is_not_elf64() {
        assert!(inspect(b"MZ\x90\x00").is_err());
        assert!(inspect(b"\x7fELF\x01\x01").is_err());
        assert!(inspect(b"\x7fELF\x02\x01\x01\x00").is_err());
    }
}
