//! The contract's examples and documentation stay in step with the `.lcm` files: every
//! channel has an example message in `lcmtypes/examples/` that encodes and decodes, and
//! `docs/channels.md` describes every channel and type.

use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap()
}

#[test]
fn every_channel_has_an_example_that_round_trips() {
    for c in lcmtypes::channels::ALL {
        let short = c
            .type_name
            .strip_prefix("grasp.")
            .unwrap()
            .strip_suffix("_t")
            .unwrap();
        let path = root()
            .join("lcmtypes/examples")
            .join(format!("{short}.json"));
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let json: serde_json::Value = serde_json::from_str(&text).unwrap();
        let t = lcmtypes::REGISTRY.by_name(c.type_name).unwrap();
        let bytes =
            (t.encode_json)(json.clone()).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        // Decoding and encoding again gives the same bytes (the file may write 0 for 0.0).
        let decoded = (t.decode_json)(&bytes).unwrap();
        assert_eq!(
            (t.encode_json)(decoded).unwrap(),
            bytes,
            "{}",
            path.display()
        );
    }
}

#[test]
fn docs_describe_every_channel_and_type() {
    let path = root().join("docs/channels.md");
    let doc = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    for c in lcmtypes::channels::ALL {
        assert!(
            doc.contains(&format!("`{}`", c.name)),
            "docs/channels.md lacks channel {}",
            c.name
        );
    }
    for t in lcmtypes::ALL_TYPES {
        assert!(
            doc.contains(&format!("`{}`", t.name)),
            "docs/channels.md lacks type {}",
            t.name
        );
        assert!(
            doc.contains(&format!("{:#018x}", t.fingerprint)),
            "docs/channels.md has a stale fingerprint for {}",
            t.name
        );
    }
}
